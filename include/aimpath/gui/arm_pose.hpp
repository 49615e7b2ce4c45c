// The arm as the 3D view draws it: its links as a polyline through the joint origins, by
// the arm stage's forward kinematics (arm::forward_kinematics), in the current pose (from
// the controller's progress along the uploaded motion when connected, else home) and in the
// planned pose at a time along the solved joint trajectory.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/link/wire.hpp"

namespace aimpath::gui {

/// The arm drawn at q: the points in V from the base to the tool, dof() + 2 of them: the
/// base (X_VB's origin), the origin of each joint's moving frame after the joints before it
/// (the end of each link), and the tool point (forward_kinematics(model, X_VB, q)).
/// tool is X_VT, whose columns n, o, a the view draws as the tool frame.
/// Precondition: q.size() == model.dof().
struct ArmSkeleton {
  std::vector<Vec3> points_V;
  Iso3 X_VT = Iso3::Identity();
};
ArmSkeleton arm_skeleton(const arm::ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q);

/// The joints at time t along trajectory: linear between the samples around t, the first
/// or the last sample's outside [t_0, t_end]. nullopt for a trajectory without samples.
std::optional<Eigen::VectorXd> joints_at(const arm::JointTrajectory& trajectory, double t);

/// Where the arm is now, as far as the console knows: when the controller's status is
/// about the motion the console uploaded (status.document_crc == uploaded_crc, non-zero),
/// that motion at progress × its duration; else nullopt (the caller draws home).
std::optional<Eigen::VectorXd> current_joints(const arm::JointTrajectory& uploaded, std::uint32_t uploaded_crc,
                                              const std::optional<link::StatusPayload>& status);

}  // namespace aimpath::gui
