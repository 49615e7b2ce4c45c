// The kinematic chain walk behind forward_kinematics, templated on the joint-vector type so
// the IK loop runs without heap allocation. Private to the arm stage.
#pragma once

#include <Eigen/Geometry>

#include "aimpath/arm/kinematics.hpp"

namespace aimpath::arm::detail {

using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;

template <bool kWithJacobian, typename Q>
Iso3 chain(const ArmModel& model, const Iso3& X_VB, const Q& q, Jacobian* J) {
  const Eigen::Index n = static_cast<Eigen::Index>(model.dof());
  Iso3 X = X_VB;
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxDof> z(3, kWithJacobian ? n : 0), o(3, kWithJacobian ? n : 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const ArmJoint& j = model.joints[static_cast<std::size_t>(i)];
    X = X * j.X_PJ;
    if constexpr (kWithJacobian) {
      z.col(i) = X.linear() * j.axis_J;
      o.col(i) = X.translation();
    }
    if (j.type == ArmJoint::Type::kRevolute) {
      X.rotate(Eigen::AngleAxisd(q[i], j.axis_J));
    } else {
      X.translate(j.axis_J * q[i]);
    }
  }
  X = X * model.X_LT;
  if constexpr (kWithJacobian) {
    J->resize(6, n);
    const Vec3 p = X.translation();
    for (Eigen::Index i = 0; i < n; ++i) {
      if (model.joints[static_cast<std::size_t>(i)].type == ArmJoint::Type::kRevolute) {
        J->col(i).template head<3>() = z.col(i).cross(p - o.col(i));
        J->col(i).template tail<3>() = z.col(i);
      } else {
        J->col(i).template head<3>() = z.col(i);
        J->col(i).template tail<3>().setZero();
      }
    }
  }
  return X;
}

}  // namespace aimpath::arm::detail
