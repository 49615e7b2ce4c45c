// Whole rehearsals on a short scenario (a straight pass of 0.2 m on a flat bottom seen by
// the sonar, 3 s of hover): the tool held on its world-fixed path in a 0.2 m/s current,
// better than without compensation; the whole planned motion (transits, approach, path,
// retreat) followed through the controller; a link loss ending in the controller's watchdog
// hold with the arm stopped; a failed thruster re-allocated around; the files of a run.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numbers>
#include <sstream>
#include <thread>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/collision/checker.hpp"
#include "aimpath/collision/transit.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/rehearsal/rehearsal.hpp"
#include "aimpath/rehearsal/site.hpp"

namespace aimpath::rehearsal {
namespace {

// Aimed from the camera at (0.3, 0, −0.3) at (0.5, ±0.1) on the bottom 1.5 m down: pan
// ±26.57°, tilt atan2(1.2, 0.2236) = 79.44°.
constexpr const char* kShortScenario = R"({
  "format": "aimpath.scenario/1",
  "name": "short-pass",
  "seed": 3,
  "site": {"bottom": {"depth": 1.5, "slope": [0.01, 0.0]}},
  "current": {"speed": 0.2, "direction_deg": 30, "gust_rms": 0.02},
  "sonar": {"beams": 24, "pings": 24, "range_noise": 0.003},
  "hover_s": 3,
  "operator": {"surface": "sonar", "mode": "flat", "step": 0.02, "speed": 0.05,
               "targets": [{"pan_deg": 26.57, "tilt_deg": 79.44}, {"pan_deg": -26.57, "tilt_deg": 79.44}]},
  "thresholds": {"tool_rms_mm": 10, "tool_max_mm": 25, "drift_max_mm": 80}
})";

RehearsalOptions short_run(bool compensation) {
  RehearsalOptions o;
  o.scenario = parse_scenario(kShortScenario, "short-pass.json");
  o.compensation = compensation;
  return o;
}

TEST(Rehearsal, CompensationHoldsTheToolWithin10mmInA02Current) {
  // The vehicle is still taking up the current's drag while the arm works (3 s of hover):
  // without compensation the tool moves with it; with it the tool stays on the path fixed
  // in the world, 10 mm RMS at most (the goal), and closer than without.
  const RehearsalResult on = run_rehearsal(short_run(true));
  const RehearsalResult off = run_rehearsal(short_run(false));
  ASSERT_EQ(on.metrics.outcome, "done") << on.metrics.message;
  ASSERT_EQ(off.metrics.outcome, "done") << off.metrics.message;
  EXPECT_GT(on.metrics.samples, 300u);  // 4 s of path at 100 Hz
  EXPECT_LE(on.metrics.tool_rms, 0.010);
  EXPECT_LT(on.metrics.tool_rms, off.metrics.tool_rms);
  EXPECT_GT(off.metrics.drift_max, 0.003);  // there was drift to compensate
  EXPECT_TRUE(on.metrics.pass);
  // The kinematic figure without compensation (the same joints on the moving vehicle) is
  // the compensated run's counterfactual: larger than what compensation achieved, and close
  // to what the run without it measured (which adds the servo's own lag).
  EXPECT_GT(on.metrics.tool_rms_plain, on.metrics.tool_rms);
  EXPECT_NEAR(off.metrics.tool_rms_plain, off.metrics.tool_rms, 0.5 * off.metrics.tool_rms);
  RecordProperty("tool_rms_mm_on_off", std::to_string(on.metrics.tool_rms * 1e3) + " " +
                                           std::to_string(off.metrics.tool_rms * 1e3));
  // The sonar's returns against the site.
  EXPECT_GE(on.metrics.sonar_within_3sigma, 0.99);
  // Every 10 ms logged, from the start to the end of the run.
  ASSERT_FALSE(on.log.empty());
  EXPECT_NEAR(on.log.back().t, on.metrics.simulated_s, 0.011);
  EXPECT_NEAR(static_cast<double>(on.log.size()), on.metrics.simulated_s * 100.0, 2.0);
}

// A joint motion of the paper's arm from q0: the waist turns by dq in T seconds on a
// cosine (peak speed pi dq / 2T), 100 Hz, the other joints held.
std::string waist_move(const Eigen::VectorXd& q0, double dq, double T) {
  arm::JointTrajectory jt;
  jt.joint_names = arm::paper_arm().joint_names();
  const int n = static_cast<int>(std::lround(T * 100.0));
  for (int k = 0; k <= n; ++k) {
    arm::JointSample s;
    s.t = k / 100.0;
    const double u = std::numbers::pi * s.t / T;
    s.q = q0;
    s.q[0] += dq * 0.5 * (1.0 - std::cos(u));
    s.qd = Eigen::VectorXd::Zero(5);
    s.qd[0] = dq * 0.5 * std::sin(u) * std::numbers::pi / T;
    s.qdd = Eigen::VectorXd::Zero(5);
    s.qdd[0] = dq * 0.5 * std::cos(u) * std::pow(std::numbers::pi / T, 2);
    jt.samples.push_back(s);
  }
  return arm::joints_to_json(arm::paper_arm(), arm::default_mount(), jt, 1.0, 0.05);
}

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Live: the scan is handed out, then the controller serves in real time; its STATUS carries
// the encoders' joints (those the world reports), a motion executed over the link moves the
// simulated arm to its last sample, and STOP during a run holds it with the arm at rest.
TEST(Rehearsal, LiveServesTheLinkReportsTheJointsAndDrivesTheArm) {
  using namespace std::chrono_literals;
  RehearsalOptions o = short_run(true);
  o.live = true;
  o.linger_s = 120.0;
  std::atomic<bool> quit{false};
  o.stop = [&] { return quit.load(); };
  std::mutex m;
  std::optional<LiveScan> scan;
  LiveState last;
  o.on_scan = [&](const LiveScan& s) {
    std::lock_guard lock(m);
    scan = s;
  };
  o.on_state = [&](const LiveState& s) {
    std::lock_guard lock(m);
    last = s;
  };
  RehearsalResult result;
  std::thread run([&] { result = run_rehearsal(o); });
  struct Join {
    std::atomic<bool>& quit;
    std::thread& run;
    ~Join() {
      quit = true;
      run.join();
    }
  } join{quit, run};
  auto state = [&] {
    std::lock_guard lock(m);
    return last;
  };
  for (int i = 0; i < 600 && !scan; ++i) std::this_thread::sleep_for(100ms);
  {
    std::lock_guard lock(m);
    ASSERT_TRUE(scan);
    EXPECT_EQ(scan->scan_V.points.size(), 24u * 24u);  // the organized mosaic: beams x pings
  }
  const LiveState at_scan = state();
  ASSERT_NE(at_scan.port, 0);
  link::UdpSocket socket(0, "127.0.0.1");
  link::ControllerClient client(socket, link::loopback(at_scan.port));
  client.request_joint_state(true);
  link::StatusPayload status = client.command(link::MessageType::kHeartbeat);
  ASSERT_TRUE(status.joints);
  ASSERT_EQ(status.joints->joint_count, 5u);
  const LiveState now = state();
  Eigen::VectorXd q0(5);
  for (int i = 0; i < 5; ++i) {
    q0[i] = status.joints->q[i];
    EXPECT_NEAR(q0[i], now.q[i], 1e-3);  // at rest: 10 ms apart, encoders of 1e-5 rad
  }
  // The waist by 0.2 rad in 2 s.
  const std::string move = waist_move(q0, 0.2, 2.0);
  const link::UploadReport up = client.upload(bytes_of(move));
  link::ExecuteOptions eo;
  eo.timeout = 20s;
  const link::ExecutionReport done = client.execute(up.document_crc, eo);
  EXPECT_EQ(done.final_status.state, link::ControllerState::kDone);
  std::this_thread::sleep_for(500ms);  // the servo settles
  status = client.command(link::MessageType::kHeartbeat);
  ASSERT_TRUE(status.joints);
  // Within 0.02 rad: the servo's world-fixed compensation re-solves the joints for the
  // vehicle's drift under station keeping (a few mm at about 1 m of reach: several mrad).
  EXPECT_NEAR(status.joints->q[0], q0[0] + 0.2, 0.02);
  for (int i = 1; i < 5; ++i) EXPECT_NEAR(status.joints->q[i], q0[i], 0.02) << i;
  // Back, and STOP half way: HOLD, the arm comes to rest short of the end.
  Eigen::VectorXd q1(5);
  for (int i = 0; i < 5; ++i) q1[i] = status.joints->q[i];
  const std::string back = waist_move(q1, -0.2, 2.0);
  const link::UploadReport up2 = client.upload(bytes_of(back));
  std::atomic<bool> ended{false};
  std::thread runner([&] {
    try {
      client.execute(up2.document_crc, eo);
    } catch (const std::exception&) {
    }
    ended = true;
  });
  std::this_thread::sleep_for(1000ms);
  link::UdpSocket stop_socket(0, "127.0.0.1");
  link::ControllerClient stopper(stop_socket, link::loopback(at_scan.port));
  stopper.request_joint_state(true);
  EXPECT_EQ(stopper.command(link::MessageType::kStop).state, link::ControllerState::kHold);
  runner.join();
  EXPECT_TRUE(ended);
  std::this_thread::sleep_for(1000ms);
  status = stopper.command(link::MessageType::kHeartbeat);
  EXPECT_EQ(status.state, link::ControllerState::kHold);
  ASSERT_TRUE(status.joints);
  double speed = 0.0;
  for (int i = 0; i < 5; ++i) speed = std::max(speed, std::abs(status.joints->qd[i]));
  EXPECT_LT(speed, 1e-2);
  EXPECT_GT(status.joints->q[0], q1[0] - 0.19);  // stopped short of the end
  EXPECT_LT(status.joints->q[0], q1[0] - 0.01);  // after moving
}

// When the arm started the path phase (the faults' T counts from there), simulated s.
double path_start(const RehearsalResult& r) {
  for (const PhaseSpan& p : r.metrics.phases)
    if (p.phase == RunPhase::kPath) return p.start;
  ADD_FAILURE() << "no path phase";
  return 0.0;
}

// Distance from p_V to the hull box (zero inside).
double distance_to_box(const collision::Box& box, const Vec3& p_V) {
  const Vec3 p_H = box.X_VH.inverse() * p_V;
  return (p_H.cwiseAbs() - 0.5 * box.size).cwiseMax(0.0).norm();
}

// The planned joints of a JOINTS.json's samples at t (s from the first): linear between them.
Eigen::VectorXd planned_q(const nlohmann::json& samples, double t) {
  std::size_t i = 1;
  while (i + 1 < samples.size() && samples[i]["t"].get<double>() < t) ++i;
  const double t0 = samples[i - 1]["t"], t1 = samples[i]["t"];
  const double w = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
  Eigen::VectorXd q(5);
  for (int j = 0; j < 5; ++j)
    q[j] = samples[i - 1]["q"][j].get<double>() * (1 - w) + samples[i]["q"][j].get<double>() * w;
  return q;
}

// The rehearsal executes the operation the vehicle will: the uploaded document starts at the
// joints the encoders read when the controller checked it, transits to the standoff, approaches,
// runs the path, retreats and transits back to the paper's arm's stow pose, and the
// controller plays all of it. In the transits the simulated joints stay within
// kTransitJointTolerance of the planned ones at the same time (nothing else moves the arm
// there), and the tool never comes nearer the site's surface or the hull than the planned
// tool by more than the scenario's tracking tolerance (tool_max_mm).
TEST(Rehearsal, TheArmFollowsTheWholePlannedMotionThroughTheController) {
  // The computed-torque servo lags a transit timed at 95 % of the joints' velocity limits
  // by about 10 mrad (measured 10-14 mrad on the built-in scenarios), and the compensation's
  // correction (a few mrad) fades out over the first 0.5 s of the transit back.
  constexpr double kTransitJointTolerance = 0.025;  // rad
  const RehearsalResult r = run_rehearsal(short_run(true));
  ASSERT_EQ(r.metrics.outcome, "done") << r.metrics.message;
  ASSERT_FALSE(r.joints_json.empty());
  const nlohmann::json doc = nlohmann::json::parse(r.joints_json);
  const nlohmann::json& samples = doc["samples"];
  ASSERT_GT(samples.size(), 2u);
  // Starts where the arm is, ends at the stow pose.
  ASSERT_EQ(r.q_encoders_at_upload.size(), 5);
  ASSERT_EQ(r.q_stow.size(), 5);
  for (int j = 0; j < 5; ++j) {
    EXPECT_EQ(samples.front()["q"][j].get<double>(), r.q_encoders_at_upload[j]) << j;
    EXPECT_NEAR(samples.back()["q"][j].get<double>(), r.q_stow[j], 1e-9) << j;
    EXPECT_NEAR(r.q_stow[j], collision::paper_arm_stow()[j], 0.0) << j;
  }
  // The encoders at upload against the true joints logged last before the run (at rest).
  const LogRow* before = nullptr;
  for (const LogRow& row : r.log)
    if (row.t <= r.metrics.execute_start) before = &row;
  ASSERT_TRUE(before);
  EXPECT_LT((before->q - r.q_encoders_at_upload).cwiseAbs().maxCoeff(), 1e-3);
  // The document's phases in order, and the run spent as long in each as planned.
  std::vector<std::string> planned;
  for (const auto& p : doc["phases"]) planned.push_back(p["phase"]);
  EXPECT_EQ(planned, (std::vector<std::string>{"transit", "approach", "path", "retreat", "transit"}));
  std::vector<PhaseSpan> run;
  for (const PhaseSpan& p : r.metrics.phases)
    if (p.phase >= RunPhase::kTransit && p.phase <= RunPhase::kTransitBack) run.push_back(p);
  ASSERT_EQ(run.size(), 5u);
  const RunPhase order[] = {RunPhase::kTransit, RunPhase::kApproach, RunPhase::kPath, RunPhase::kRetreat,
                            RunPhase::kTransitBack};
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(run[k].phase, order[k]) << k;
    // A phase runs from its first sample to the next phase's first (the last: to its own last).
    const double t_begin = doc["phases"][k]["t_begin_s"];
    const double t_end = k + 1 < 5 ? doc["phases"][k + 1]["t_begin_s"].get<double>() : doc["phases"][k]["t_end_s"].get<double>();
    EXPECT_NEAR(run[k].duration(), t_end - t_begin, 0.011) << to_string(order[k]);  // a 10 ms setpoint period
  }
  EXPECT_GT(run[0].duration(), 0.5);
  EXPECT_GT(run[4].duration(), 0.5);
  // In the transits: the joints, and the tool's distances to the surface and the hull.
  const collision::Box hull = collision::paper_hull();
  const double tolerance = r.scenario.thresholds.tool_max_mm * 1e-3;
  std::size_t rows = 0;
  double worst_q = 0.0, nearest_surface = 1e9, nearest_hull = 1e9;
  for (const LogRow& row : r.log) {
    if (row.phase != RunPhase::kTransit && row.phase != RunPhase::kTransitBack) continue;
    ++rows;
    const Eigen::VectorXd q_plan = planned_q(samples, row.t - r.metrics.execute_start);
    worst_q = std::max(worst_q, (row.q - q_plan).cwiseAbs().maxCoeff());
    EXPECT_LE((row.q - q_plan).cwiseAbs().maxCoeff(), kTransitJointTolerance) << "t = " << row.t;
    const Vec3 p_VT_plan = arm::forward_kinematics(arm::paper_arm(), arm::default_mount(), q_plan).translation();
    const double surface_plan = distance_to_surface(r.scenario.site, r.X_WV_ref * p_VT_plan);
    const double surface = distance_to_surface(r.scenario.site, row.p_WT);
    EXPECT_GE(surface, surface_plan - tolerance) << "t = " << row.t;
    const double hull_plan = distance_to_box(hull, p_VT_plan);
    const double hull_now = distance_to_box(hull, row.X_WV.inverse() * row.p_WT);
    EXPECT_GE(hull_now, hull_plan - tolerance) << "t = " << row.t;
    nearest_surface = std::min(nearest_surface, surface - surface_plan);
    nearest_hull = std::min(nearest_hull, hull_now - hull_plan);
  }
  EXPECT_NEAR(static_cast<double>(rows), (run[0].duration() + run[4].duration()) * 100.0, 2.0);
  EXPECT_NEAR(r.metrics.transit_joint_max, worst_q, 1e-12);  // the metric is this figure
  EXPECT_EQ(r.metrics.transit_samples, rows);
  RecordProperty("transit_joint_max_mrad", std::to_string(worst_q * 1e3));
  RecordProperty("tool_nearer_than_planned_mm",
                 std::to_string(-nearest_surface * 1e3) + " (surface) " + std::to_string(-nearest_hull * 1e3) + " (hull)");
  // The arm ends at rest at the stow pose.
  EXPECT_LT((r.log.back().q - r.q_stow).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT(r.metrics.arm_speed_end, 1e-3);
  // The path's figures are the path phase's alone: as many rows as the path lasts.
  EXPECT_NEAR(static_cast<double>(r.metrics.samples), run[2].duration() * 100.0, 2.0);
}

TEST(Rehearsal, LinkLossEndsInTheWatchdogsHoldWithTheArmStopped) {
  // 1 s into the path the surface link goes: heartbeats stop, the controller's watchdog
  // (50 ms) holds, no setpoint follows, the servo holds the last reference and the arm
  // comes to rest. The log runs on to the end.
  RehearsalOptions o = short_run(true);
  o.faults.push_back(parse_fault("link-loss@1.0"));
  const RehearsalResult r = run_rehearsal(o);
  EXPECT_EQ(r.metrics.outcome, "hold");
  ASSERT_TRUE(r.metrics.hold_at.has_value());
  const double lost = path_start(r) + 1.0;
  EXPECT_GT(*r.metrics.hold_at, lost);
  EXPECT_LE(*r.metrics.hold_at - lost, 0.050 + 0.004);  // the watchdog, plus two steps
  EXPECT_LT(r.metrics.arm_speed_end, 1e-3);
  EXPECT_FALSE(r.metrics.pass);
  // After the hold the reference no longer moves.
  const LogRow* first = nullptr;
  for (const LogRow& row : r.log)
    if (row.t > *r.metrics.hold_at + 0.01) {
      if (!first) first = &row;
      EXPECT_LT((row.q_cmd - first->q_cmd).norm(), 1e-12);
    }
  EXPECT_GT(r.log.back().t, *r.metrics.hold_at + 0.9);
  bool reported = false;
  for (const Event& e : r.events) reported = reported || e.what.find("watchdog") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(Rehearsal, FailedThrusterIsAllocatedAround) {
  RehearsalOptions o = short_run(true);
  o.faults.push_back(parse_fault("thruster-fail:0@0.5"));
  const RehearsalResult r = run_rehearsal(o);
  EXPECT_EQ(r.metrics.outcome, "done") << r.metrics.message;
  EXPECT_LE(r.metrics.tool_rms, 0.010);
  bool reported = false;
  for (const Event& e : r.events) reported = reported || e.what.find("allocation is redone over the other 7") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(Rehearsal, NavigationJumpIsCaughtAndTheOperationHeld) {
  // The navigation's position jumps 0.2 m 1 s into the path: faster than the vehicle can
  // move, so the monitor sends STOP within that step and the controller holds.
  RehearsalOptions o = short_run(true);
  o.faults.push_back(parse_fault("nav-jump@1"));
  const RehearsalResult r = run_rehearsal(o);
  EXPECT_EQ(r.metrics.outcome, "hold");
  ASSERT_TRUE(r.metrics.hold_at.has_value());
  EXPECT_LE(*r.metrics.hold_at - (path_start(r) + 1.0), 0.005);
  bool caught = false;
  for (const Event& e : r.events) caught = caught || e.what.find("the navigation jumped") != std::string::npos;
  EXPECT_TRUE(caught);
}

TEST(Rehearsal, FaultsAreParsedOrRefused) {
  EXPECT_EQ(parse_fault("nav-jump@2.5").kind, Fault::Kind::kNavJump);
  EXPECT_DOUBLE_EQ(parse_fault("nav-jump@2.5").t, 2.5);
  EXPECT_EQ(parse_fault("thruster-fail:7@0").thruster, 7u);
  EXPECT_EQ(parse_fault("sonar-dropout").kind, Fault::Kind::kSonarDropout);
  EXPECT_EQ(to_string(parse_fault("link-loss@3")), "link-loss@3");
  for (const char* bad : {"link-loss", "link-loss@-1", "link-loss@x", "thruster-fail:8@1", "thruster-fail:@1", "melt@1"})
    EXPECT_THROW(parse_fault(bad), InputError) << bad;
}

TEST(Rehearsal, WritesItsFiles) {
  RehearsalOptions o = short_run(true);
  o.scenario.current.speed = 0.0;
  const RehearsalResult r = run_rehearsal(o);
  const auto dir = std::filesystem::temp_directory_path() / ("aimpath_rehearsal_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  write_rehearsal(r, dir);
  for (const char* f : {"metrics.json", "log.csv", "plot_tool_error.svg", "plot_vehicle.svg", "plot_thrust.svg",
                        "plot_torque.svg", "camera.png", "top.png", "side.png", "scan.ply", "joints.json"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / f)) << f;
  std::ifstream in(dir / "metrics.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  EXPECT_EQ(m["format"], "aimpath.sim_metrics/1");
  EXPECT_EQ(m["outcome"], "done");
  EXPECT_EQ(m["pass"], true);
  std::ifstream png(dir / "camera.png", std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  std::ifstream csv(dir / "log.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,phase,x,y,z,roll,pitch,yaw,q_", 0), 0u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aimpath::rehearsal
