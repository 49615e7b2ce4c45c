// The timed tool trajectory turned into joint motion: IK at every controller sample,
// continuous along the trajectory (each sample seeded by the one before, so the branch
// never switches), q̇ and q̈ by finite differences on the sample times.
#pragma once

#include <functional>

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::arm {

/// The part of the operation a sample belongs to (transit, approach, path, retreat).
using Phase = motion::Phase;

struct JointSample {
  double t = 0.0;
  Eigen::VectorXd q, qd, qdd;  // dof() each: rad (m), rad/s, rad/s²
  double position_error = 0.0;  // m, FK tool point vs the sample's p
  double approach_error = 0.0;  // rad, FK a vs the sample's a
  double roll_residual = 0.0;   // rad, FK n vs the sample's n about a (free for 5-DOF)
  IkStatus status = IkStatus::kSolved;
  /// The tool pose the sample was solved for (vehicle frame), written to JOINTS.json so
  /// that a receiving controller checks q by its own forward kinematics against it.
  std::optional<IkTarget> target;
  Phase phase = Phase::kPath;
};

struct JointTrajectory {
  std::vector<std::string> joint_names;
  std::vector<JointSample> samples;
};

struct SolveOptions {
  IkOptions ik;
  std::optional<Eigen::VectorXd> q_current;  // the arm's joints now: seeds the first sample
  // Where the branch is free to choose: false for joints at which the arm collides (the
  // collision stage's check, given by the operation); such a sample counts against its
  // branch as an unsolved one does. Empty: not asked.
  std::function<bool(const Eigen::VectorXd& q)> collision_free;
  // The approach onto the first sample and the retreat from the last, this far along their
  // a (m, arm::ApproachOptions::standoff; 0: the path alone): where the branch is free to
  // choose, each branch is judged on them too, solved from its first and last joints as
  // arm::with_approach_and_retreat solves them, by the same count (a sample unsolved, at a
  // joint limit or colliding counts against the branch).
  double standoff = 0.0;
};

/// IK for every sample, each seeded by the previous solution. The first sample: from
/// q_current when given (the global solve if that fails); else every IK branch of it is
/// followed and the one fitting the arm best is kept (fewest unreachable or colliding
/// samples, those of the approach and retreat with options.standoff included, then the
/// lowest limit ratio: away from wrist singularities).
/// A sample IK cannot solve keeps its best miss and status; nothing is thrown for it
/// (validate() reports it). Throws InputError if q_current has the wrong size or is not
/// finite, or standoff is not finite and >= 0.
JointTrajectory solve_joint_trajectory(const ArmModel& model, const Iso3& X_VB,
                                       const motion::TimedTrajectory& timed,
                                       const SolveOptions& options = {});

/// Fills qd, qdd from q and t: second-order central differences on the non-uniform grid,
/// one-sided at the ends; a single sample gets zeros.
void differentiate(JointTrajectory& trajectory);

}  // namespace aimpath::arm
