// What the operator's console knows and allows, without a window: the camera's aim, the
// target list, the planning form, the check's VALID / NOT VALID state, what is enabled,
// and the controller. It drives one operation::Operation (as `aimpath` does, so the two
// cannot disagree); its long steps (load, plan, check, execute) run on one worker
// thread, never on the caller's, so a window drawing from it never freezes.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/link/sender.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/operation/operation.hpp"
#include "aimpath/path/targets.hpp"
#include "aimpath/raycast/bvh.hpp"

namespace aimpath::gui {

/// The planning form as the operator fills it in (names as on the command line).
struct PlanForm {
  std::string mode = "auto";            // auto | flat | transect | template
  std::string template_expression;      // template mode: y = f(x), muParser syntax (--template)
  std::string template_points;          // template mode: a CSV of x,y instead (--template-points)
  double template_length = 0.0;         // template mode: metres; 0 = |A_1A_2| (--template-length)
  bool skip_off_surface = false;        // template mode: leave out samples off the mesh
  double step = 0.0;                    // metres; 0 = the mode's default
  double standoff = 0.0;                // metres
  std::string orientation = "surface";  // surface | face | smooth
  double speed = 0.05;                  // m/s, the tool's speed (the check's timing)
  bool bridge_gaps = false;             // transect: bridge interruptions
  bool slow_down = false;               // the check times the path under the joint limits
                                        // (ik --slow-down): slower only where they ask
};

/// The arm the check solves for (as ik's and reach's --arm, --tool-link, --mount).
struct ArmForm {
  std::string urdf;                            // "" = the paper's 5-DOF arm
  std::string tool_link;                       // "" = the only leaf link
  std::string mount = arm::kDefaultMountText;  // "x y z roll pitch yaw", m and degrees
};

/// One target of the list: the indication and, when the surface has been hit, A_i.
struct TargetRow {
  path::Indication indication;
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  std::optional<Vec3> point_V;  // the ray's hit on the scan mesh (or the plan's A_i)
};

enum class Validation { kNotChecked, kValid, kNotValid };

/// The scan mesh for display and the offline camera: the scan's mesh (or the surface
/// model's, for a cloud) with a BVH over it, and the lighter copy the 3D view draws
/// (display_lod, made on the worker with the mesh). Immutable once made.
struct SceneMesh {
  TriangleMesh mesh;
  std::unique_ptr<raycast::Bvh> bvh;
  Eigen::AlignedBox3d bounds;
  TriangleMesh display;  // at most the model's display faces (set_display_faces)
};

/// The 3D view's default level of detail, triangles.
inline constexpr std::size_t kDefaultDisplayFaces = 100000;

class ConsoleModel {
 public:
  ConsoleModel();
  /// Cancels the running step and joins the worker.
  ~ConsoleModel();
  ConsoleModel(const ConsoleModel&) = delete;
  ConsoleModel& operator=(const ConsoleModel&) = delete;

  operation::Operation& operation() { return op_; }

  // ---- The camera ----
  void set_camera_position(const Vec3& p_V);
  Vec3 camera_position() const;
  /// Sets the aim; tilt is kept in [-90, 90] degrees, pan wrapped to (-180, 180].
  void set_pan_tilt(double pan_deg, double tilt_deg);
  void nudge_pan_tilt(double dpan_deg, double dtilt_deg);
  double pan_deg() const;
  double tilt_deg() const;
  /// Where the optical axis meets the scene mesh now; nullopt without a mesh or on a miss.
  std::optional<Vec3> aim_point() const;

  // ---- The scan (worker) ----
  /// Loads a cloud or mesh file on the worker (Operation::load_scan) and prepares its
  /// display mesh. The result goes to last_result().
  void load(const std::string& path);
  /// Takes a scan a front end made (the simulator's sonar: a mesh or a cloud) on the
  /// worker, as load() takes a file's (Operation::set_scan); the result goes to
  /// last_result() as "scan".
  void set_scan(operation::Scan scan);
  /// The display mesh, null before a mesh is known.
  std::shared_ptr<const SceneMesh> scene() const;
  /// The most triangles SceneMesh::display has (> 0) for scenes made from now on.
  void set_display_faces(std::size_t faces);

  // ---- Targets ----
  /// The button and the space bar: adds the camera's current axis as an indication.
  /// false (nothing added) while a step runs.
  bool set_target();
  bool undo();
  void clear();
  std::vector<TargetRow> targets() const;

  // ---- Plan (worker) ----
  /// Applies the form to the operation. Returns an empty string, or a one-line error (a
  /// template expression that does not parse, a negative value), the form not applied.
  std::string set_form(const PlanForm& form);
  PlanForm form() const;
  /// Loads the arm (a URDF file is read here, on the caller's thread) and sets its mount.
  /// Returns "" or a one-line error naming the file or the field, the arm not changed.
  /// Discards the check (reach and joint motion).
  std::string set_arm_form(const ArmForm& form);
  ArmForm arm_form() const;
  /// The template of the form as it will be placed (path::sample_template, Eq. 14), in the
  /// template plane (x along A_1A_2, y to the left), for the editor's preview: over the form's
  /// length, else |A_1A_2| of the first two targets' points, else 1 m; 200 steps (the given
  /// points as they are). Empty outside template mode, or when the template does not
  /// evaluate (set_form says why).
  std::vector<Eigen::Vector2d> template_preview() const;
  /// Why the last plan's mode is the one it ran, in words (auto's decision from the plane
  /// fit, or "requested"); empty before a plan.
  std::string mode_explanation() const;
  /// Operation::plan on the worker; false when not enabled (see can_plan).
  bool plan();
  /// Reach, then smooth and solve (the arm's validation) on the worker; false when not
  /// enabled (see can_check).
  bool check();

  // ---- Controller ----
  /// Connects to HOST:PORT (a UDP socket; nothing is sent). Returns "" or the error.
  std::string connect(const std::string& host_port);
  bool connected() const;
  std::string controller_name() const;
  /// Asks for execution: enabled only when valid and connected and idle. Execution then
  /// waits for confirm_execute() (or cancel_execute()).
  bool request_execute();
  bool awaiting_confirmation() const;
  /// Uploads and executes on the worker. false when no confirmation was pending or the
  /// state changed since.
  bool confirm_execute();
  void cancel_execute();
  /// STOP: cancels the running step and, when connected, sends STOP on its own socket
  /// (never waits for the worker). Always enabled.
  void stop();
  std::optional<link::StatusPayload> controller_status() const;
  /// Re-arms the controller after a HOLD (STOP or its watchdog): Operation::rearm on the
  /// STOP socket, off the caller's thread; the state it leaves becomes controller_status()
  /// and the log says "rearm: ok: controller HOST:PORT in state S" (or why not). false when
  /// not connected.
  bool rearm();
  /// Asks the controller for its STATUS (a HEARTBEAT on the STOP socket), as rearm().
  /// false when not connected or while a step runs (a HEARTBEAT feeds the controller's
  /// watchdog, which must see only the running execution's own).
  bool query_status();
  /// Re-arming is offered when connected and the controller's last state is HOLD.
  bool can_rearm() const;
  /// Asks for the controller's STATUS as query_status() does, on a socket of its own and
  /// without a log line (the live mode's periodic look at the arm); at most one at a time:
  /// false while one is under way, a step runs, or not connected.
  bool poll_status();
  /// The arm's joints as the controller last reported them (STATUS with the joint state,
  /// when its count is the check's arm's); nullopt when it reports none.
  std::optional<Eigen::VectorXd> reported_joints() const;
  std::optional<Eigen::VectorXd> reported_joint_speeds() const;
  /// Live (a controller that reports the arm's joints): the check starts the motion where
  /// the arm is, as its controller requires: a collision-free transit from the reported
  /// joints to the path and back there (the vehicle's hull as the paper's box and the scan's
  /// surface, docs/safety.md). Without reported joints the check is NOT VALID, saying so.
  void set_start_at_reported_joints(bool on);

  // ---- Progress ----
  bool busy() const;
  operation::Progress progress() const;
  /// Cancels the running step (Operation::cancel).
  void cancel();
  /// Blocks until the worker is idle (for scripts and tests).
  void wait_idle();

  // ---- What the panels show ----
  bool can_set_target() const;
  bool can_plan() const;
  bool can_check() const;
  bool can_execute() const;
  bool can_stop() const { return true; }
  Validation validation() const;
  /// "VALID: <the solve's valid line>" / "NOT VALID: <the first failing sample, as
  /// `aimpath ik` prints it>" / "not checked".
  std::string validation_text() const;
  /// The last step's name and result ("plan", its status, message, details, warnings).
  std::pair<std::string, operation::Result> last_result() const;
  /// The latest result of the step name ("load", "plan", "check", "execute"), if any.
  std::optional<operation::Result> result_of(const std::string& name) const;
  /// Every step's first line, oldest first (the console's log).
  std::vector<std::string> log() const;

 private:
  void post(std::string name, std::function<operation::Result()> job);
  void worker_loop();
  void record(const std::string& name, const operation::Result& result);
  void make_scene_from(const TriangleMesh& mesh);
  bool command_async(link::MessageType type, const std::string& name);
  void poll_loop();

  operation::Operation op_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::pair<std::string, std::function<operation::Result()>>> jobs_;
  bool running_job_ = false;
  bool quit_ = false;

  Vec3 camera_V_ = Vec3(0.30, 0.0, -0.30);
  double pan_deg_ = 0.0;
  double tilt_deg_ = 60.0;
  std::vector<TargetRow> targets_;
  PlanForm form_;
  ArmForm arm_form_;
  std::shared_ptr<const SceneMesh> scene_;
  std::size_t display_faces_ = kDefaultDisplayFaces;
  bool confirming_ = false;
  bool check_failed_ = false;  // the last check did not produce a joint motion
  std::string check_message_;
  std::pair<std::string, operation::Result> last_;
  std::map<std::string, operation::Result> results_;
  std::vector<std::string> log_;

  std::unique_ptr<link::UdpSocket> socket_, stop_socket_;
  std::unique_ptr<link::ControllerClient> client_, stop_client_;
  std::optional<link::StatusPayload> status_;
  std::vector<std::thread> stoppers_;
  bool start_at_reported_ = false;
  std::unique_ptr<link::UdpSocket> poll_socket_;
  std::unique_ptr<link::ControllerClient> poll_client_;
  bool poll_wanted_ = false, polling_ = false;
  std::condition_variable poll_cv_;
  std::thread poller_;  // started by connect()

  std::thread worker_;  // last: started after everything it reads
};

}  // namespace aimpath::gui
