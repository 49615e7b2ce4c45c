// The trajectory a controller may execute, read again from the uploaded document and
// checked on the receiving side: a trajectory becomes executable only when it is complete
// and has passed the arm or motion stage's checks again here.
//
//  - JOINTS.json ("aimpath.joints/1"): every check of the arm stage's arm::find_violation
//    against the controller's own arm model (not the limits written in the document): the
//    document's joint names equal the model's, in order; per sample finite values, t
//    strictly increasing, reachable (the IK errors written in the file within the IK's
//    accept tolerances), q inside the position limits, |q̇| and |q̈| inside the velocity
//    and acceleration limits, and the first sample at the arm's current joints when known.
//    The setpoints' tool pose (p, a, n) is forward kinematics of q on the controller's arm
//    and mount.
//  - TIMED.json ("aimpath.timed/1"): the checks of the motion stage's parser
//    (motion::parse_timed_json: format, frame "vehicle", speed/accel/rate_hz numbers,
//    rate_hz > 0, samples with t, p, a, n, unit a and n, t strictly increasing, all finite)
//    and the speeds (what a tool-space controller can check without IK): every sample's
//    speed and the chord speed |p[k+1] − p[k]| / (t[k+1] − t[k]) at most the document's
//    cruise speed (+ kSpeedMargin). Reachability of a TIMED document is not checked here
//    (it needs the IK of every sample; send JOINTS.json for a controller that checks it).
//
// The scan is the link's own (a validating JSON scanner with exact std::from_chars
// numbers, tests/link/trajectory_test.cpp shows it equal to the motion stage's parser)
// rather than a JSON tree, so the check fits in the upload's 50 ms budget (figures:
// docs/performance.md, UDP link).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/link/setpoint.hpp"

namespace aimpath::link {

/// Relative slack on the TIMED speed checks: a slowed-down trajectory is resampled by
/// cubic Hermite interpolation (motion::time_scale), whose chords may run a little off
/// the sampled speed profile.
inline constexpr double kSpeedMargin = 0.01;

struct TrajectoryChecks {
  /// The controller's arm (JOINTS documents); nullptr = the paper's arm.
  const arm::ArmModel* arm = nullptr;
  /// The arm's mount on the vehicle: the setpoints' p, a, n of a JOINTS document.
  Iso3 X_VB = arm::default_mount();
  /// Tolerances and the current joints (arm::find_violation's options).
  arm::ValidationOptions validation;
  /// A JOINTS sample whose written IK errors exceed these is unreachable (the IK's own
  /// accept tolerances, arm::IkOptions).
  double position_tolerance = 1e-4;  // m
  double angle_tolerance = 1e-3;     // rad
};

struct ReceivedTrajectory {
  std::string format;                    // kTimedFormat or kJointsFormat
  std::vector<std::string> joint_names;  // JOINTS only
  /// One setpoint per sample, index = sample index: t, p, a, n; and q (joint_count
  /// joints) for JOINTS. Executed at their times t.
  std::vector<Setpoint> setpoints;
  double duration_s = 0.0;  // t of the last sample
};

/// Reads and checks document (name stands for it in messages). Throws InputError naming
/// name and the JSON path for a malformed document or a failed check
/// ("received document: samples[3].a: expected a unit vector"; "received document: sample
/// 12 (t = 0.120 s): joint 'elbow' velocity 1.32 rad/s exceeds 1 (try --slow-down)"), also
/// for an arm of more than kMaxSetpointJoints joints.
ReceivedTrajectory check_trajectory(std::span<const std::uint8_t> document, std::string_view name,
                                    const TrajectoryChecks& checks = {});

}  // namespace aimpath::link
