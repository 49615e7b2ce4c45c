// The receiving side's checks of an uploaded trajectory, against the controller's own arm:
// what a controller may execute. The document is read by the link's reader
// (link::read_document: the layout, numbers finite, t strictly increasing), then
//
//  - JOINTS.json ("aimpath.joints/1"): solved for this controller: the document's "arm"
//    is the controller's arm model's name and its "mount" the controller's mount X_VB
//    (within kMountPositionTolerance and kMountAngleTolerance), the joint names the
//    model's, in order. Then the motion from q and t alone, never from the numbers the
//    file states about itself (its q̇, q̈ and IK errors are ignored): q inside the
//    position limits (and the first sample at the arm's current joints when known);
//    continuity (no joint moves between two samples faster than its velocity limit +
//    kContinuityMargin); q̇ and q̈ by the planner's finite differences
//    (arm::differentiate) inside the velocity and acceleration limits: every check of
//    arm::find_violation against the controller's own model. The tool pose by forward
//    kinematics of q on the controller's arm and mount becomes the setpoints' p, a, n,
//    and where a sample states its planned pose ("p", "a"; "n" when the task is "pose")
//    it must lie within the IK's accept tolerances of it.
//  - TIMED.json ("aimpath.timed/1"): link::check_tool_motion (unit a and n as the motion
//    stage's reader requires them, and the speeds), and every point reachable by the
//    controller's arm at its mount (arm::solve_joint_trajectory, the planner's IK: the
//    position limits included; the joint rates of a TIMED document are not judged, its
//    setpoints carry no joints), by default reached by Newton steps along the planner's
//    branch first, with the planner's verdict (TrajectoryChecks::timed_reach_fast).
//
// `aimpath listen` wraps check_trajectory as link::Controller's DocumentValidator.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/link/document.hpp"
#include "aimpath/link/setpoint.hpp"

namespace aimpath::link_checks {

/// A document's mount may differ from the controller's by this much and count as the
/// same: together they move the tool by at most ~2e-5 m on a 1.2 m arm, a fifth of the
/// IK's accept tolerance (1e-4 m).
inline constexpr double kMountPositionTolerance = 1e-5;  // m
inline constexpr double kMountAngleTolerance = 1e-5;     // rad
/// Relative slack of the continuity check on the joints' velocity limits: the chord
/// between two samples of a time-optimal motion may run slightly above the velocity at
/// the samples, which the finite differences judge exactly.
inline constexpr double kContinuityMargin = 0.01;

struct TrajectoryChecks {
  /// The controller's arm (JOINTS documents); nullptr = the paper's arm.
  const arm::ArmModel* arm = nullptr;
  /// The arm's mount on the vehicle: the setpoints' p, a, n of a JOINTS document.
  Iso3 X_VB = arm::default_mount();
  /// Tolerances and the current joints (arm::find_violation's options).
  arm::ValidationOptions validation;
  /// The forward kinematics of a JOINTS sample within these of its stated pose, and the
  /// IK of a TIMED point within these of it (the IK's own accept tolerances, arm::IkOptions).
  double position_tolerance = 1e-4;  // m
  double angle_tolerance = 1e-3;     // rad
  /// TIMED documents: solve the IK of every point (the planner's solve,
  /// arm::solve_joint_trajectory, about 10 µs a sample).
  bool timed_reach = true;
  /// The same verdict, fast (arms of fewer than 6 joints): the planner's branch, then one
  /// damped Newton step of its IK from the previous sample's joints, kept where forward
  /// kinematics puts the tool within the tolerances inside the joint limits, else the
  /// planner's local solve; a point not reached hands the verdict to the planner's solve
  /// (the refusal and its message are the planner's). false: the planner's solve alone.
  bool timed_reach_fast = true;
  /// Threads of the fast reach check (this one included; the segments of the samples and
  /// the branches' coarse passes): the check runs inside the controller's handling of END,
  /// and STOP is handled right after it (docs/protocol.md).
  unsigned threads = 2;
};

struct ReceivedTrajectory {
  std::string format;                    // link::kTimedFormat or link::kJointsFormat
  std::vector<std::string> joint_names;  // JOINTS only
  /// One setpoint per sample, index = sample index: t, p, a, n; and q (joint_count
  /// joints) for JOINTS. Executed at their times t.
  std::vector<link::Setpoint> setpoints;
  double duration_s = 0.0;  // t of the last sample
  /// TIMED: the reach check accepted every point by the fast path (timed_reach_fast)
  /// without handing the verdict to the planner's solve.
  bool reached_by_newton_steps = false;
};

/// Reads and checks document (name stands for it in messages). Throws InputError naming
/// name and the JSON path for a malformed document or a failed check
/// ("received document: samples[3].a: expected a unit vector"; "received document: sample
/// 12 (t = 0.120 s): joint 'elbow' velocity 1.32 rad/s exceeds 1";
/// "received document: mount: solved for the mount xyz (0.3, 0, -0.9) m, …, this
/// controller's arm is mounted at xyz (0.3, 0, -0.8) m, …").
ReceivedTrajectory check_trajectory(std::span<const std::uint8_t> document, std::string_view name,
                                    const TrajectoryChecks& checks = {});

}  // namespace aimpath::link_checks
