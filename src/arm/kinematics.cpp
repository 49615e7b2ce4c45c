#include "aimpath/arm/kinematics.hpp"

#include "chain.hpp"

namespace aimpath::arm {

Iso3 forward_kinematics(const ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q) {
  return detail::chain<false>(model, X_VB, q, nullptr);
}

Iso3 forward_kinematics(const ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q, Jacobian& J) {
  return detail::chain<true>(model, X_VB, q, &J);
}

}  // namespace aimpath::arm
