// One supervised manipulative operation, as the operator carries it out: a scan becomes a
// surface model; the operator's indications (camera rays) become targets on it; a tool
// path is planned through them (paper §3–5), smoothed and timed (§6), turned into joint
// motion of the arm and validated; and only then uploaded to the arm's controller and
// executed. Front ends drive this one Operation (the `aimpath` command does), so that
// no two of them can disagree.
//
// Each step returns a Result (a status and the one-line message the command line prints)
// instead of throwing, and each change of an input discards exactly what was derived from
// it: a new scan re-plans, a new mount re-solves, and nothing stale is ever sent.
//
// Threads: every method may be called from any thread. Steps (plan, smooth, solve, reach,
// upload, execute) run on the caller's thread, one at a time (a second waits for the
// first); reads (scan(), plan(), ...) return the latest published results at once, also
// while a step runs, as shared pointers to immutable data. An input changed while a step
// runs makes that step's result stale: it is discarded (Status::kStale), never published.
// The library prints nothing, exits nothing and owns no sockets: upload and execute use
// the link::ControllerClient the front end gives them.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "aimpath/arm/approach.hpp"
#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/place.hpp"
#include "aimpath/arm/reach.hpp"
#include "aimpath/arm/time_optimal.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/collision/checker.hpp"
#include "aimpath/collision/motion_check.hpp"
#include "aimpath/collision/transit.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/link/document.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"
#include "aimpath/path/planner.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "aimpath/surface/mesher.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace aimpath::operation {

/// How a step ended. The command line maps them to its exit codes (docs/formats.md).
enum class Status {
  kOk,            // done; its results are published
  kInvalidInput,  // the input the user gave is malformed (a file's content, a value)
  kIoError,       // a file cannot be read
  kFailed,        // valid input on which the computation cannot succeed (a ray misses,
                  // the arm cannot follow the path)
  kRefused,       // the controller answered and refused (its reason in the message)
  kNotReady,      // what the step needs is missing (no scan, no plan, not valid, ...)
  kCancelled,     // cancel() was called while the step ran
  kStale,         // an input changed while the step ran: its result was discarded
};

/// "ok", "invalid input", "i/o error", "failed", "refused", "not ready", "cancelled", "stale".
const char* to_string(Status status);

/// What a step says: its status, one line (the error, or what was done), and for a
/// successful step the lines of its report and its warnings, as the command line prints
/// them.
struct Result {
  Status status = Status::kOk;
  std::string message;                // one line; empty for kOk when details say it all
  std::vector<std::string> details;   // report lines ("mode: transect (requested)", ...)
  std::vector<std::string> warnings;  // one line each, without "warning:"
  bool ok() const { return status == Status::kOk; }
};

/// Where a long step is: its name ("plan"), its phase ("meshing the scan") and the
/// fraction of the step done, 0..1. running is false between steps.
struct Progress {
  std::string step;
  std::string phase;
  double fraction = 0.0;
  bool running = false;
};

// ---- What the operator gives -------------------------------------------------------

/// The scan the surface is built from, in the vehicle frame V: a point cloud (plane-fitted
/// and meshed here) or a mesh (used as given; its plane fit is of its vertices).
struct Scan {
  std::string source;                 // file name, or what produced it ("sonar ping 3")
  std::optional<PointCloud> cloud;    // exactly one of cloud and mesh is set
  std::optional<TriangleMesh> mesh;
  std::vector<std::string> warnings;  // the reader's, one line each
};

/// How the surface model is made from the scan.
struct SurfaceOptions {
  surface::MeshOptions mesher;          // a cloud's meshing
  surface::PlaneFitOptions plane_fit;   // flatness thresholds of auto included
  double normal_radius = 0.0;           // the scan normals' radius, 0 = automatic
  std::optional<double> smooth_radius;  // unset: the orientation's default
  double tool_radius = cloud::kDefaultToolRadius;
};

/// How the path is planned through the targets (everything of path::PlanRequest but the
/// indications and the surface, which the operation supplies).
struct PlanOptions {
  path::PlanMode mode = path::PlanMode::kAuto;
  double step = 0.0;  // flat: 0 = the targets only; template: 0 = path::kDefaultTemplateStep
  path::Orientation orientation = path::Orientation::kSurface;
  double standoff = 0.0;
  bool bridge_gaps = false;
  bool skip_off_surface = false;
  std::optional<double> template_length;
  path::TemplateCurve template_curve;  // template mode only
};

/// How the planned path becomes a timed tool path (§6).
struct MotionOptions {
  motion::SmoothOptions smooth;
  motion::TimingOptions timing;
};

/// What ArmSetup::collision holds unless a front end says otherwise: the hull of Table 1 as
/// a box (collision::paper_hull()), no surface of its own (the operation's surface model's
/// mesh is taken), the default 2 cm clearance.
collision::Obstacles default_obstacles();

/// The arm, where it is mounted on the vehicle, and how its motion is solved and checked.
struct ArmSetup {
  std::shared_ptr<const arm::ArmModel> model;  // null: the paper's 5-DOF arm
  Iso3 X_VB = arm::default_mount();            // arm base B in the vehicle frame V
  arm::SolveOptions solve;                     // q_current: where the arm is now
  arm::ValidationOptions validation;
  // Time the path under the joint limits (arm::time_optimal): the tool at the requested
  // speed wherever the arm allows, slower only where it must. Else the timing as given.
  bool slow_down = false;
  // The approach onto the path's first point along a from a standoff, and the retreat
  // from its last (arm::with_approach_and_retreat); standoff 0: the path alone.
  arm::ApproachOptions approach;
  // Collisions (the collision stage, docs/safety.md): every sample of the motion, and the
  // steps between, is checked against its hull and surface with its clearance; a null
  // surface is the operation's surface model's mesh when there is one. A motion closer than
  // the margin is not valid (arm::ValidationIssue::Kind::kCollision, naming the phase). On
  // by default: the hull of Table 1 (collision::paper_hull()) with the 2 cm margin, and the
  // surface model's mesh. Unset: nothing is checked for collisions (unsafe; an explicit
  // choice of the front end).
  std::optional<collision::Obstacles> collision = default_obstacles();
  // Transits (collision::plan_transit, needs `collision`): from transit_from to the path's
  // first sample, and from its last back to transit_back; prepended and appended to the
  // joint motion (Joints::phases says which sample is which).
  std::optional<Eigen::VectorXd> transit_from, transit_back;
  collision::TransitOptions transit;
};

// ---- What the operation derives (immutable once published) ------------------------

/// The surface model: the fitted plane where the mode needs one, the prepared mesh where
/// it needs one (both when auto or template on a cloud), built lazily by plan().
struct SurfaceModel {
  std::string source;  // the scan's file, named in the trajectory document
  std::optional<surface::PlaneFit> plane_fit;
  std::shared_ptr<const path::MeshSurface> mesh;
  std::optional<surface::MeshStats> meshing;  // when the mesh was made here from a cloud
  std::vector<std::string> warnings;          // "scan.ply: 3 degenerate faces dropped"
};

/// A tool path and how it came about: planned here (request and result set), or given
/// as a TRAJ.json document (only document set).
struct Plan {
  std::string source;                       // the TRAJ.json file when given, else empty
  path::TrajectoryDocument document;        // what TRAJ.json holds
  std::optional<path::PlanRequest> request;  // as planned here
  std::optional<path::PlanResult> result;
  std::vector<std::string> warnings;        // the reader's and the planner's
};

/// The smoothed, timed tool path.
struct Timed {
  std::string source;                          // the TIMED.json file when given
  std::optional<motion::SmoothPath> smoothed;  // unset when given as TIMED.json
  motion::TimedTrajectory timed;               // at the requested speed (solve() may slow it)
};

/// Which planned points the arm reaches from its mount, and (after place()) where the
/// vehicle should hover instead.
struct Reach {
  std::shared_ptr<const arm::ArmModel> model;
  Iso3 X_VB = Iso3::Identity();
  arm::ReachReport report;               // from the vehicle where it is
  std::optional<arm::PlaceResult> place;  // place(): the move, and the reach from there
};

/// The arm's joint motion for the timed path and its validation.
struct Joints {
  std::shared_ptr<const arm::ArmModel> model;
  Iso3 X_VB = Iso3::Identity();
  motion::TimedTrajectory timed;  // as solved (time-optimal with ArmSetup::slow_down)
  arm::JointTrajectory joints;
  // The timed path's duration over the one solved (1 when not slower): how much slower the
  // tool is overall. Where and why it is slower: time_optimal.
  double slow_down_factor = 1.0;
  std::optional<arm::TimeOptimalReport> time_optimal;  // with ArmSetup::slow_down
  std::optional<arm::ValidationIssue> issue;  // nullopt: VALID, the arm can do it
  bool valid() const { return !issue.has_value(); }
  // With ArmSetup::collision: the phase of each sample of joints (transit, path), the
  // check of the whole motion, and the transits (when asked).
  std::vector<collision::Phase> phases;
  std::optional<collision::MotionCheck> collision;
  bool collision_hull = false, collision_surface = false;  // what it was checked against
  std::optional<collision::Transit> transit_in, transit_out;
};

/// The document for the controller (JOINTS.json from solve(), or a file's bytes) and
/// what the controller has said of it.
struct Upload {
  std::string name;                   // file name, or "joints" for the solved motion
  std::vector<std::uint8_t> bytes;
  link::DocumentSummary summary;
  bool accepted = false;              // acknowledged whole, identical by CRC-32
  link::UploadReport report;
  std::optional<link::StatusPayload> status;  // the controller's latest STATUS
};

class Operation {
 public:
  Operation();
  ~Operation();
  Operation(const Operation&) = delete;
  Operation& operator=(const Operation&) = delete;

  // ---- The scan ----
  /// Reads a cloud or a mesh (by content: io::is_mesh_file) in the frame options give.
  /// Replaces the scan; discards the surface model and everything planned on it.
  Result load_scan(const std::string& path, const io::LoadOptions& options = {});
  /// Replaces the scan with one the front end made (a sonar ping, a scene).
  void set_scan(Scan scan);
  /// Replaces the surface model with one the front end built (its scan is then unknown);
  /// discards everything planned on the previous one.
  void set_surface(SurfaceModel surface);
  /// Replaces how the surface is made; discards the surface model and what depends on it.
  void set_surface_options(const SurfaceOptions& options);

  // ---- The operator's indications ----
  /// Appends a camera ray (the button press); discards the plan.
  void add_indication(const path::Indication& indication);
  /// Removes the last indication; false when there was none. Discards the plan.
  bool undo_indication();
  /// Removes every indication; discards the plan.
  void clear_indications();
  /// Replaces every indication (a TARGETS.json file); discards the plan.
  void set_indications(std::vector<path::Indication> indications);

  // ---- The plan ----
  /// Replaces the planning options; discards the plan.
  void set_plan_options(const PlanOptions& options);
  /// Builds what the mode needs of the surface model (the plane fit; the mesh, its BVH
  /// and normals), then targets and tool path (path::plan). kNotReady without a scan or
  /// indications; kInvalidInput / kFailed as the planner throws (the message names the
  /// target or the point). details: "mode: M (why)", "quality: ...", and with the
  /// accuracy model "accuracy: ...".
  Result plan();
  /// Replaces the plan with a TRAJ.json document (read by path::read_trajectory_json);
  /// discards what depends on it. kInvalidInput for a document without points.
  Result load_trajectory(const std::string& path);

  // ---- Smoothing and timing ----
  void set_motion_options(const MotionOptions& options);
  /// The plan's path smoothed by a cubic B-spline within the tolerance and timed at the
  /// tool speed (motion::smooth_path, motion::time_path). kNotReady without a plan.
  /// details: "smooth: ...", "timing: ...".
  Result smooth();
  /// Replaces the timed path with a TIMED.json document; discards the joint motion.
  Result load_timed(const std::string& path);

  // ---- The arm ----
  /// Replaces the arm, its mount or its solve options; discards the joint motion and the
  /// reach report (the plan and the timed path stay).
  void set_arm(ArmSetup setup);
  /// Which planned points the arm reaches from its mount (arm::check_reach). kNotReady
  /// without a plan. details: "reach: K of N planned points reachable by ARM ...".
  Result reach();
  /// reach(), then where the vehicle should hover (arm::find_place within options' bounds,
  /// the collision hook as given) so that the arm reaches every planned point and the
  /// approach's standoff points with its margins; published in reach_result()->place.
  /// Unless options bring their own verify, the pose found is verified on its whole motion
  /// as solve() makes it from there: the plan smoothed and timed with the motion options,
  /// solved with the arm setup (slow_down, validation; the approach at options.standoff; no
  /// transits), checked against ArmSetup::collision (the hull moved with the vehicle, the
  /// surface where it is); the next pose meeting every margin when it fails. kFailed
  /// (naming the best pose found and what it misses, or what failed from there) when no
  /// pose in the bounds meets them, or none's whole motion passes. details: the reach
  /// line, then "place: move the vehicle by x .. m, y .. m, z .. m, yaw .. deg (in the
  /// vehicle frame now): ...", then "verified: the whole motion from the moved vehicle is
  /// valid: ...; N poses verified".
  Result place(const arm::PlaceOptions& options);
  /// The joint motion for the timed path (IK per sample; of a timed motion with phases,
  /// its path samples), then with ArmSetup::approach the approach and retreat along a
  /// (arm::with_approach_and_retreat), then validated (arm::find_violation), every sample
  /// naming its phase. With ArmSetup::slow_down the path is timed anew by
  /// arm::time_optimal at the timed path's speed, acceleration and rate: slower only where
  /// the joint limits ask. It times the SmoothPath smooth() made; a path from a TIMED.json
  /// file has none, so its samples (1 mm apart) are fitted again within 0.1 mm and that is
  /// timed. Where its 100 Hz samples exceed a joint limit by up to 5 % (between the
  /// timing's stations), it is timed again with the limits lowered by that excess (at most
  /// 4 rounds). With ArmSetup::collision, transits are planned to and from the path as asked
  /// and the whole motion is checked for collisions (a transit that cannot be planned is
  /// kFailed naming why). A motion that is not valid is published (a console shows its
  /// first failing sample) and returned as kFailed with the issue's message. kNotReady
  /// without a timed path. details: "ik: ...", ["approach: ...",] ["slow-down: ...",
  /// "slow: <stretch>" per slow stretch,] ["transit: ...",] "clearance: ..." (or "collisions: not checked ..." with
  /// ArmSetup::collision unset), "valid: ...".
  Result solve();
  /// smooth() then solve() in one step, as §6 does for a planned path; with
  /// ArmSetup::slow_down the tool slows only where the limits ask.
  Result smooth_and_solve();

  // ---- The controller ----
  /// Takes a document to send as it is (TIMED.json or JOINTS.json bytes), checked by
  /// link::inspect_document; kInvalidInput names name and the place.
  Result load_document(std::vector<std::uint8_t> bytes, const std::string& name);
  /// Uploads the document: the valid joint motion of solve() when no document was loaded
  /// (kNotReady when there is none, or it is not valid), else the loaded one. kRefused
  /// with the controller's reason; kFailed when it does not answer in time.
  /// details: "NAME (FORMAT, N samples, B bytes, crc32 0xC) accepted by HOST:PORT in K
  /// chunks, R retransmitted".
  Result upload(link::ControllerClient& client, const link::SendOptions& options = {});
  /// Executes the uploaded document and waits for DONE; on_status sees every STATUS.
  /// kNotReady when nothing current was accepted (the solution changed since: upload
  /// again); kRefused / kFailed as link::ControllerClient::execute throws.
  Result execute(link::ControllerClient& client, const link::ExecuteOptions& options = {},
                 const std::function<void(const link::StatusPayload&)>& on_status = {});
  /// Sends STOP (whatever the operation's state) and returns the controller's reply.
  /// Never waits for a running step.
  Result stop(link::ControllerClient& client, const link::SendOptions& options = {});
  /// Sends ARM: a controller in HOLD (after a STOP or its watchdog) leaves it, to READY
  /// (IDLE when it holds no trajectory); in any other state nothing changes. kFailed when
  /// it does not answer in time, or is still in HOLD after it. Never waits for a running
  /// step. details: "rearm: controller HOST:PORT in state S".
  Result rearm(link::ControllerClient& client, const link::SendOptions& options = {});

  // ---- Progress and cancellation ----
  /// The running step's progress (running false when none runs).
  Progress progress() const;
  /// Called on the step's thread at every phase; must not call back into the Operation's
  /// steps (reads are fine).
  void set_progress_listener(std::function<void(const Progress&)> listener);
  /// Asks the running step to stop at its next phase; it returns kCancelled and publishes
  /// nothing. No effect when no step runs.
  void cancel();

  // ---- Reads: the latest published state (null / empty when there is none) ----
  std::shared_ptr<const Scan> scan() const;
  SurfaceOptions surface_options() const;
  std::shared_ptr<const SurfaceModel> surface() const;
  std::vector<path::Indication> indications() const;
  PlanOptions plan_options() const;
  std::shared_ptr<const Plan> plan_result() const;
  MotionOptions motion_options() const;
  std::shared_ptr<const Timed> timed() const;
  ArmSetup arm_setup() const;
  /// The arm the operation plans for (the paper's arm when ArmSetup::model is null).
  std::shared_ptr<const arm::ArmModel> arm_model() const;
  std::shared_ptr<const Reach> reach_result() const;
  std::shared_ptr<const Joints> joints() const;
  std::shared_ptr<const Upload> upload_state() const;

 private:
  struct State;
  class StepScope;
  Result smooth_step(StepScope& step);
  Result solve_step(StepScope& step);
  std::unique_ptr<State> state_;
};

}  // namespace aimpath::operation
