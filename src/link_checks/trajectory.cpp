#include "aimpath/link_checks/trajectory.hpp"

#include <cmath>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"
#include "common/json_rules.hpp"

namespace aimpath::link_checks {
namespace {

using jsonio::fail;

std::string list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return "[" + s + "]";
}

ReceivedTrajectory check_joints(link::ReceivedDocument doc, std::string_view name, const TrajectoryChecks& checks) {
  const arm::ArmModel& model = checks.arm != nullptr ? *checks.arm : arm::paper_arm();
  const std::vector<std::string> expected = model.joint_names();
  if (doc.joint_names != expected)
    fail(name, "joints", "the document's joints " + list(doc.joint_names) + " are not the controller's arm " +
                             (model.name.empty() ? "" : "'" + model.name + "' ") + list(expected));
  const auto dof = static_cast<Eigen::Index>(expected.size());

  arm::JointTrajectory jt;
  jt.joint_names = expected;
  jt.samples.reserve(doc.setpoints.size());
  for (std::size_t i = 0; i < doc.setpoints.size(); ++i) {
    const link::Setpoint& sp = doc.setpoints[i];
    const link::JointsSample& in = doc.joints[i];
    arm::JointSample s;
    s.t = sp.t;
    s.q = Eigen::Map<const Eigen::VectorXd>(sp.q.data(), dof);
    s.qd = Eigen::Map<const Eigen::VectorXd>(in.qd.data(), dof);
    s.qdd = Eigen::Map<const Eigen::VectorXd>(in.qdd.data(), dof);
    s.position_error = in.position_error_m;
    s.approach_error = in.approach_error_deg * M_PI / 180.0;
    s.roll_residual = in.roll_residual_deg * M_PI / 180.0;
    const bool reached = std::abs(s.position_error) <= checks.position_tolerance &&
                         std::abs(s.approach_error) <= checks.angle_tolerance;
    s.status = reached ? arm::IkStatus::kSolved : arm::IkStatus::kUnreachable;
    jt.samples.push_back(std::move(s));
  }
  // The arm stage's validation, against the controller's own model.
  if (const auto issue = arm::find_violation(model, jt, checks.validation)) fail(name, "", issue->message());

  ReceivedTrajectory out;
  out.format = std::move(doc.format);
  out.joint_names = std::move(doc.joint_names);
  out.setpoints = std::move(doc.setpoints);
  for (std::size_t i = 0; i < out.setpoints.size(); ++i) {
    link::Setpoint& sp = out.setpoints[i];
    const Iso3 X_VT = arm::forward_kinematics(model, checks.X_VB, jt.samples[i].q);
    for (int k = 0; k < 3; ++k) {
      const auto j = static_cast<std::size_t>(k);
      sp.p_VT[j] = X_VT.translation()[k];
      sp.n_V[j] = X_VT.linear()(k, 0);
      sp.a_V[j] = X_VT.linear()(k, 2);
    }
  }
  out.duration_s = doc.duration_s;
  return out;
}

}  // namespace

ReceivedTrajectory check_trajectory(std::span<const std::uint8_t> document, std::string_view name,
                                    const TrajectoryChecks& checks) {
  link::ReceivedDocument doc = link::read_document(document, name);
  if (doc.format == link::kJointsFormat) return check_joints(std::move(doc), name, checks);
  link::check_tool_motion(doc, name);
  ReceivedTrajectory out;
  out.format = std::move(doc.format);
  out.setpoints = std::move(doc.setpoints);
  out.duration_s = doc.duration_s;
  return out;
}

}  // namespace aimpath::link_checks
