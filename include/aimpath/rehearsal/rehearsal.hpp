// The rehearsal: a whole supervised operation run against the simulated vehicle, arm and
// work site before a dive (`aimpath sim`). The vehicle hovers under station keeping in the
// scenario's current; the multibeam sonar sweeps the site; the operation stage builds the
// surface, takes the scripted operator's camera indications, plans, smooths, solves and
// validates, with collision-free transits from the arm's joints as its encoders read them
// (and back to the arm's stow pose, where the arm has one); the whole motion (transit,
// approach, path, retreat, transit back) is uploaded over a real loopback UDP link to a
// link::Controller (the controller of `aimpath listen`, with the same checks) whose
// setpoints drive the simulated arm; the run is measured against the exact site.
//
// World-fixed compensation (on by default): the path was planned in the vehicle frame at
// scan time, V_ref, which the station keeping then holds (X_WD). Each control step the
// arm's servo re-solves the IK for the setpoint's tool pose held fixed in the world,
// X_WD · X_VT, seen from the navigation's vehicle pose now; off, it plays the setpoints'
// joints as they are and the tool moves with the vehicle.
//
// Times: the simulation runs as fast as it can (or paced to the wall clock with
// realtime); the controller's clock is the simulation's, so its watchdog and setpoint
// times are simulated seconds. docs/simulator.md describes the run, the faults and the
// outputs.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include <limits>

#include "aimpath/core/types.hpp"
#include "aimpath/rehearsal/scenario.hpp"

namespace aimpath::rehearsal {

/// A fault injected into the run. t: seconds after the arm starts the path phase (after the
/// transit and the approach).
struct Fault {
  enum class Kind { kLinkLoss, kThrusterFail, kSonarDropout, kNavJump };
  Kind kind = Kind::kLinkLoss;
  double t = 0.0;
  std::size_t thruster = 0;  // kThrusterFail: which (0-based, docs/simulator.md's order)
};

/// "link-loss@T", "thruster-fail:K@T", "sonar-dropout", "nav-jump@T" (T seconds, >= 0).
/// Throws InputError naming the text and what is wrong.
Fault parse_fault(std::string_view text);
std::string to_string(const Fault& fault);

/// The live mode's scan (RehearsalOptions::live): what the operator's console builds its
/// surface from, as the scripted operation does.
struct LiveScan {
  PointCloud scan_V;                  // the sonar mosaic in V_ref (organized)
  Vec3 p_VS = Vec3::Zero();           // the sonar's origin in V (the organized mesher's sensor)
  Iso3 X_WV_ref = Iso3::Identity();   // the navigation's pose when the scan was taken
};

/// The world as the live mode reports it at 100 Hz (RehearsalOptions::on_state).
struct LiveState {
  double t = 0.0;                     // simulated s
  Iso3 X_WV = Iso3::Identity();       // the true vehicle pose
  Iso3 X_WV_ref = Iso3::Identity();   // V_ref (identity before the scan)
  Eigen::VectorXd q, qd;              // the true joints, rad and rad/s
  std::uint16_t port = 0;             // the controller's UDP port on 127.0.0.1
};

struct RehearsalOptions {
  Scenario scenario;
  bool compensation = true;
  std::vector<Fault> faults;
  /// Pace the simulation to the wall clock; after the scripted run keep the controller
  /// serving (for `aimpath send`) for linger_s seconds or until stop() returns true.
  bool realtime = false;
  double linger_s = 0.0;
  std::uint16_t port = 0;  // the controller's UDP port on 127.0.0.1 (0: any free one)
  /// The controller's watchdog (simulated time); the link's 50 ms when unset.
  std::optional<std::chrono::milliseconds> watchdog;
  /// Progress lines (the run's phases, the operation stage's messages), one at a time.
  std::function<void(const std::string&)> progress;
  std::function<bool()> stop;
  /// Live (the operator's console, `aimpath console --sim`): the hover and the sweep run as
  /// fast as they can, on_scan gets the mosaic, then no scripted operation: the run is
  /// paced to the wall clock and the controller serves for linger_s seconds or until stop()
  /// returns true, whatever is executed over the link driving the arm (as after a realtime
  /// run). The controller's STATUS carries the encoders' joints to senders that ask.
  bool live = false;
  std::function<void(const LiveScan&)> on_scan;
  /// Called at 100 Hz with the world's state (on the run's thread; keep it short).
  std::function<void(const LiveState&)> on_state;
};

/// Where the run is. While the controller plays the motion, the phase of the setpoint it
/// played last, as the uploaded JOINTS.json names it (transit, approach, path, retreat;
/// the transit after the path is kTransitBack); kExecute is the execute stage's time
/// around it (waiting for the controller to start, settling after DONE or HOLD).
enum class RunPhase {
  kStart, kHover, kSweep, kPlan, kUpload, kExecute,
  kTransit, kApproach, kPath, kRetreat, kTransitBack,
  kLinger, kLive
};
/// "start", "hover", "sweep", "plan", "upload", "execute", "transit", "approach", "path",
/// "retreat", "transit-back", "linger", "live".
const char* to_string(RunPhase phase);

/// A stretch of the run in one phase, simulated s (end = the next one's start).
struct PhaseSpan {
  RunPhase phase = RunPhase::kStart;
  double start = 0.0, end = 0.0;
  double duration() const { return end - start; }
};

/// One row of the 100 Hz log.
struct LogRow {
  double t = 0.0;
  RunPhase phase = RunPhase::kStart;
  Iso3 X_WV = Iso3::Identity();  // true vehicle pose
  Eigen::VectorXd q, q_cmd;      // true joints, the servo's reference
  Vec3 p_WT = Vec3::Zero();      // true tool point
  Vec3 a_WT = Vec3::UnitZ();     // true tool approach axis
  double tool_error = std::numeric_limits<double>::quiet_NaN();  // m, while executing
  double thrust_total = 0.0;     // N, Σ |f_i|
  Eigen::VectorXd tau;           // N·m, the arm's joint torques
};

/// Something that happened, at simulated time t.
struct Event {
  double t = 0.0;
  std::string what;
};

/// Pass or fail of one threshold.
struct Check {
  std::string name;
  double value = 0.0, limit = 0.0;
  bool pass = false;
};

struct Metrics {
  std::string outcome = "failed";  // "done" (the path ran to its end), "hold", "failed"
  std::string message;             // why, when not done
  // The tool against the planned path in W (time-aligned), in the path phase only (the
  // transits, the approach and the retreat are judged apart).
  double tool_rms = 0.0, tool_max = 0.0;             // m
  double approach_rms_deg = 0.0, approach_max_deg = 0.0;
  double surface_rms = 0.0, surface_max = 0.0;       // tool point to the true surface, m
  std::size_t samples = 0;                            // log rows in the figures
  // Without compensation, kinematically: the tool were the setpoints' joints played exactly
  // on the vehicle's true pose (what compensation removes; the servo's own error aside).
  double tool_rms_plain = 0.0, tool_max_plain = 0.0;  // m
  // The whole motion (transits, approach, path, retreat): the tool against the planned
  // motion in W, and in the transits the joints against the planned joints (both
  // time-aligned), max over the joints of |q - q_planned|.
  double motion_tool_max = 0.0;                       // m
  double transit_joint_rms = 0.0, transit_joint_max = 0.0;  // rad
  std::size_t transit_samples = 0;                    // log rows in the transits
  // The vehicle from its setpoint.
  double drift_rms = 0.0, drift_max = 0.0;   // while executing, m
  double drift_max_run = 0.0;                // over the whole run, m
  double attitude_max_deg = 0.0;             // while executing
  // Thrusters over the run.
  double thrust_mean = 0.0;        // N, mean of Σ|f_i|
  double thrust_impulse = 0.0;     // N·s, ∫ Σ|f_i| dt
  double thrust_peak_fraction = 0.0;   // max |f_i| / f_max
  double saturated_fraction = 0.0;     // of the steps
  // Joints over the run: peak |τ| and the limit.
  std::vector<std::string> joint_names;
  std::vector<double> peak_torque, torque_limit;
  double peak_torque_fraction = 0.0;
  double arm_speed_end = 0.0;  // rad/s, max |q̇_i| at the end of the run
  // The scan.
  std::size_t sonar_pings = 0, sonar_returns = 0, sonar_beams = 0;
  double sonar_range_error_rms = 0.0;       // m, measured − true range
  double sonar_within_3sigma = 0.0;         // fraction of the returns
  // The plan.
  std::string mode;
  std::size_t plan_points = 0, joint_samples = 0;
  double path_length = 0.0;    // m, the planned path's
  double path_duration = 0.0;  // s, the whole motion's (the JOINTS document's, transits included)
  // Time.
  double simulated_s = 0.0, wall_s = 0.0, physics_wall_s = 0.0;
  double real_time_factor = 0.0;    // simulated / wall, the whole run
  double physics_real_time_factor = 0.0;  // simulated / wall spent stepping
  std::size_t physics_steps = 0;
  double execute_start = -1.0, execute_end = -1.0;  // simulated s
  std::optional<double> hold_at;                    // the controller's HOLD, simulated s
  std::vector<PhaseSpan> phases;                    // the run's phases in order, start to end
  std::vector<Check> checks;
  bool pass = false;
};

struct RehearsalResult {
  Scenario scenario;
  bool compensation = true;
  std::vector<Fault> faults;
  std::vector<Event> events;
  std::vector<LogRow> log;
  Metrics metrics;
  std::vector<std::string> joint_names;
  // For the pictures: the scan pose, the planned and executed tool paths in W, the camera
  // at the first indication.
  Iso3 X_WV_scan = Iso3::Identity();
  Iso3 X_WV_ref = Iso3::Identity();  // the navigation's pose at the scan: V_ref, the frame the plan is in
  std::vector<Vec3> planned_W, executed_W;
  std::vector<OperatorAim> aims;
  // The planned transits' tool paths in W (empty without transits).
  std::vector<Vec3> planned_transit_W, planned_transit_back_W;
  PointCloud scan_V;       // the sonar mosaic in V_ref (organized), as the surface was built from
  std::string joints_json; // the JOINTS.json uploaded to the controller (empty if none was)
  // The arm's joints as the encoders read them when the controller checked the upload
  // (the document's first sample is checked against them); empty if nothing was uploaded.
  Eigen::VectorXd q_encoders_at_upload;
  // The stow pose the motion transits back to (empty: the arm declares none, no transit back).
  Eigen::VectorXd q_stow;
  std::uint16_t port = 0;  // where the controller listened
};

/// Runs the scenario. Never throws for what happens in the run (a plan that fails, a
/// fault, the physics going unstable): that is the outcome, with everything logged up to
/// it. Throws InputError for a scenario the simulator cannot build (an arm pose of the
/// wrong size), IoError when the controller's port cannot be bound.
RehearsalResult run_rehearsal(const RehearsalOptions& options);

/// The files of a run but the scan, each (name, contents): metrics.json, log.csv, the
/// plots (plot_*.svg), the pictures (camera.png, top.png, side.png) and joints.json (the
/// document uploaded, when there was one).
std::vector<std::pair<std::string, std::string>> rehearsal_files(const RehearsalResult& result);

/// metrics.json ("aimpath.sim_metrics/1") and the 100 Hz log as CSV.
std::string metrics_json(const RehearsalResult& result);
std::string log_csv(const RehearsalResult& result);

/// Writes rehearsal_files into dir (created if missing), all or none, after scan.ply (the
/// mosaic, for `aimpath mesh`). Throws IoError.
void write_rehearsal(const RehearsalResult& result, const std::filesystem::path& dir);

/// The lines `aimpath sim` prints: the outcome, the figures against the thresholds, where
/// the files are.
std::string rehearsal_summary(const RehearsalResult& result, const std::filesystem::path& dir);

}  // namespace aimpath::rehearsal
