// The whole of §6 in one call, for front ends (`aimpath demo` uses it): the planned
// trajectory smoothed, timed, turned into joint motion, slowed down if asked, validated.
#pragma once

#include <optional>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::arm {

struct MotionRequest {
  motion::SmoothOptions smooth;   // --tolerance
  motion::TimingOptions timing;   // --speed, --accel, --rate
  Iso3 X_VB = default_mount();    // --mount
  SolveOptions solve;             // IK options, --current
  ValidationOptions validation;   // --current (same joints), tolerances
  bool slow_down = true;          // --slow-down
};

struct MotionPlan {
  motion::SmoothPath smoothed;
  motion::TimedTrajectory timed;      // after the slow-down
  JointTrajectory joints;
  double slow_down_factor = 1.0;
  std::optional<ValidationIssue> issue;  // nullopt: the arm can do it

  bool ok() const { return !issue.has_value(); }
};

/// smooth_path → time_path → (slow_down | solve_joint_trajectory) → find_violation.
/// A validation failure is returned in issue (the demo reports it); bad input throws as
/// smooth_path and time_path do (InputError, ProcessingError).
MotionPlan plan_motion(const path::Trajectory& trajectory, const ArmModel& model, const MotionRequest& request);

}  // namespace aimpath::arm
