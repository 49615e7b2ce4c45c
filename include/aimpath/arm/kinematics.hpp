// Forward kinematics and the geometric Jacobian of a serial arm mounted on the vehicle
// (Craig [40], ch. 3 and 5): X_VT(q) = X_VB · Π_i (X_PJ_i · Joint_i(q_i)) · X_LT.
#pragma once

#include <Eigen/Core>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/core/types.hpp"

namespace aimpath::arm {

/// Joints in one chain at most (the kinematics runs on the stack).
inline constexpr int kMaxDof = 16;

using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof>;

/// The tool pose in V for joint positions q (dof()). Columns of X_VT.linear() are the
/// tool's n, o, a. Precondition: q.size() == model.dof().
Iso3 forward_kinematics(const ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q);

/// The tool pose and the geometric Jacobian (6 × dof) at the tool point, in V: rows 0–2
/// the tool point's linear velocity, rows 3–5 the tool's angular velocity, per unit q̇.
Iso3 forward_kinematics(const ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q, Jacobian& J);

}  // namespace aimpath::arm
