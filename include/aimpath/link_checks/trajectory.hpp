// The receiving side's checks of an uploaded trajectory, against the controller's own arm:
// what a controller may execute. The document is read by the link's reader
// (link::read_document: the layout, numbers finite, t strictly increasing), then
//
//  - JOINTS.json ("aimpath.joints/1"): every check of the arm stage's arm::find_violation
//    against the controller's own arm model (not the limits written in the document): the
//    document's joint names equal the model's, in order; reachable (the IK errors written
//    in the file within the IK's accept tolerances), q inside the position limits, |q̇|
//    and |q̈| inside the velocity and acceleration limits, and the first sample at the
//    arm's current joints when known. The setpoints' tool pose (p, a, n) is forward
//    kinematics of q on the controller's arm and mount.
//  - TIMED.json ("aimpath.timed/1"): link::check_tool_motion (unit a and n as the motion
//    stage's reader requires them, and the speeds). Reachability of a TIMED document is
//    not checked (it needs the IK of every sample; send JOINTS.json for a controller that
//    checks it).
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
  std::string format;                    // link::kTimedFormat or link::kJointsFormat
  std::vector<std::string> joint_names;  // JOINTS only
  /// One setpoint per sample, index = sample index: t, p, a, n; and q (joint_count
  /// joints) for JOINTS. Executed at their times t.
  std::vector<link::Setpoint> setpoints;
  double duration_s = 0.0;  // t of the last sample
};

/// Reads and checks document (name stands for it in messages). Throws InputError naming
/// name and the JSON path for a malformed document or a failed check
/// ("received document: samples[3].a: expected a unit vector"; "received document: sample
/// 12 (t = 0.120 s): joint 'elbow' velocity 1.32 rad/s exceeds 1 (try --slow-down)").
ReceivedTrajectory check_trajectory(std::span<const std::uint8_t> document, std::string_view name,
                                    const TrajectoryChecks& checks = {});

}  // namespace aimpath::link_checks
