#include "aimpath/gui/arm_pose.hpp"

#include <algorithm>

#include "aimpath/arm/kinematics.hpp"

namespace aimpath::gui {

ArmSkeleton arm_skeleton(const arm::ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q) {
  ArmSkeleton skeleton;
  skeleton.points_V.push_back(X_VB.translation());
  // The chain cut after joint k with no tool offset: its "tool" is joint k's moving frame.
  arm::ArmModel part;
  part.X_LT = Iso3::Identity();
  for (std::size_t k = 0; k < model.dof(); ++k) {
    part.joints.push_back(model.joints[k]);
    skeleton.points_V.push_back(arm::forward_kinematics(part, X_VB, q.head(static_cast<Eigen::Index>(k + 1))).translation());
  }
  skeleton.X_VT = arm::forward_kinematics(model, X_VB, q);
  skeleton.points_V.push_back(skeleton.X_VT.translation());
  return skeleton;
}

std::optional<Eigen::VectorXd> joints_at(const arm::JointTrajectory& trajectory, double t) {
  const auto& s = trajectory.samples;
  if (s.empty()) return std::nullopt;
  if (!(t > s.front().t)) return s.front().q;
  if (t >= s.back().t) return s.back().q;
  const auto after = std::upper_bound(s.begin(), s.end(), t, [](double v, const arm::JointSample& x) { return v < x.t; });
  const arm::JointSample& b = *after;
  const arm::JointSample& a = *(after - 1);
  const double span = b.t - a.t;
  const double w = span > 0.0 ? (t - a.t) / span : 1.0;
  return Eigen::VectorXd((1.0 - w) * a.q + w * b.q);
}

std::optional<Eigen::VectorXd> current_joints(const arm::JointTrajectory& uploaded, std::uint32_t uploaded_crc,
                                              const std::optional<link::StatusPayload>& status) {
  if (!status || uploaded_crc == 0 || status->document_crc != uploaded_crc || uploaded.samples.empty())
    return std::nullopt;
  const double t0 = uploaded.samples.front().t, t1 = uploaded.samples.back().t;
  return joints_at(uploaded, t0 + std::clamp(status->progress, 0.0, 1.0) * (t1 - t0));
}

}  // namespace aimpath::gui
