// Inverse kinematics of a serial arm for a tool pose target. An arm with fewer than six
// joints (the paper's 5-DOF arm) is given the tool position and the approach axis a only:
// roll about a is free and its residual (the angle of n) is reported, as MoveIt advises.
// Six or more joints: the full frame. Damped least squares (Levenberg–Marquardt with the
// damping E + w̄ of Sugihara 2011), stable near singularities; joint limits by projection.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/core/types.hpp"

namespace aimpath::arm {

enum class IkStatus {
  kSolved,       // within the accept tolerances, inside the joint limits
  kJointLimit,   // the best pose found presses on a joint limit and misses
  kUnreachable,  // the best pose found misses (out of the workspace)
};

std::string to_string(IkStatus status);

/// The tool target in V (unit a; unit n ⟂ a, used by 6-DOF arms and for the roll residual).
struct IkTarget {
  Vec3 p_VT = Vec3::Zero();
  Vec3 a = Vec3::UnitZ() * -1.0;
  Vec3 n = Vec3::UnitX();
};

struct IkOptions {
  int max_iterations = 60;
  double converge = 1e-10;           // stop iterating below this error (m and rad)
  double position_tolerance = 1e-4;  // m: accepted as solved
  double angle_tolerance = 1e-3;     // rad: approach (and, 6-DOF, roll) accepted
  double damping = 1e-4;             // w̄: the damping floor, m² (Sugihara's bias)
};

struct IkSolution {
  IkStatus status = IkStatus::kUnreachable;
  Eigen::VectorXd q;
  double position_error = 0.0;  // m, |p(q) − p_VT|
  double approach_error = 0.0;  // rad, angle between a(q) and a
  double roll_residual = 0.0;   // rad, angle of n(q) from n about a (free for 5-DOF)
  int iterations = 0;
};

/// Local solve from q_seed (dof()); nearest solution on q_seed's branch. The result is
/// always checked by forward kinematics (the errors reported are FK's).
IkSolution solve_ik(const ArmModel& model, const Iso3& X_VB, const IkTarget& target,
                    const Eigen::VectorXd& q_seed, const IkOptions& options = {});

/// Global solve: q_ref first, then a fixed grid of seeds over the joint ranges; of the
/// solved ones the nearest to q_ref (the branch an operator expects), else the best miss.
IkSolution solve_ik_global(const ArmModel& model, const Iso3& X_VB, const IkTarget& target,
                           const Eigen::VectorXd& q_ref, const IkOptions& options = {});

/// Every distinct solution the global seeds find (joints differing by more than 1e-3),
/// nearest to q_ref first; empty when none solves.
std::vector<IkSolution> solve_ik_branches(const ArmModel& model, const Iso3& X_VB, const IkTarget& target,
                                          const Eigen::VectorXd& q_ref, const IkOptions& options = {});

/// The arm's home: q = 0 clamped into the limits.
Eigen::VectorXd home(const ArmModel& model);

}  // namespace aimpath::arm
