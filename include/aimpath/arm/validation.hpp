// Validation before anything is output or sent (as ros2_control validates a trajectory,
// and more): every sample reachable, q, q̇, q̈ within limits, all finite, t strictly
// increasing, the first sample at the arm's current joints when they are known. And the
// slow-down that lowers the speed until the velocity and acceleration limits hold.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>

#include "aimpath/arm/joint_trajectory.hpp"

namespace aimpath::arm {

struct ValidationOptions {
  std::optional<Eigen::VectorXd> q_current;  // the arm's joints now
  double current_tolerance = 0.01;           // rad (m): first sample vs q_current, per joint
  double limit_margin = 1e-9;                // relative slack on the limits (rounding)
};

struct ValidationIssue {
  // kCollision: set by the collision stage's check (collision::check_motion), never by find_violation.
  enum class Kind { kNotFinite, kTime, kUnreachable, kPosition, kVelocity, kAcceleration, kCurrent, kCollision };
  Kind kind = Kind::kNotFinite;
  std::size_t index = 0;  // first failing sample (0-based)
  double t = 0.0;
  std::string reason;     // "joint 'elbow' velocity 1.32 rad/s exceeds 1 rad/s"

  /// "sample 12 (t = 0.120 s): <reason>"
  std::string message() const;
};

/// The first problem, scanning samples in order (per sample: finite, time, reachability,
/// position, velocity, acceleration; the current-joints check on sample 0), or nullopt.
std::optional<ValidationIssue> find_violation(const ArmModel& model, const JointTrajectory& trajectory,
                                              const ValidationOptions& options = {});

/// Throws ProcessingError(issue.message()) for the first problem.
void validate(const ArmModel& model, const JointTrajectory& trajectory, const ValidationOptions& options = {});

/// max over samples and joints of max(|q̇|/q̇_max, sqrt(|q̈|/q̈_max)): the motion fits the
/// velocity and acceleration limits when this is <= 1 (time scaling by k divides it by 1/k).
double limit_ratio(const ArmModel& model, const JointTrajectory& trajectory);

struct SlowDownResult {
  motion::TimedTrajectory timed;
  JointTrajectory joints;
  double factor = 1.0;  // speed multiplier applied (1 = unchanged)
  int rounds = 0;
};

/// Lowers the speed (uniform time scaling, motion::time_scale) until limit_ratio <= 1:
/// k = 0.97 / ratio per round, at most 8 rounds. Returns the input unchanged when it already
/// fits, or when a sample is unreachable (slowing down cannot help; validate() reports it).
SlowDownResult slow_down(const ArmModel& model, const Iso3& X_VB, const motion::TimedTrajectory& timed,
                         const SolveOptions& options = {});

}  // namespace aimpath::arm
