#include "aimpath/link_checks/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"
#include "common/json_rules.hpp"

namespace aimpath::link_checks {
namespace {

using jsonio::fail;

constexpr double kDeg = 180.0 / M_PI;

std::string fmt(double v, const char* spec = "%.4g") {
  char buf[48];
  std::snprintf(buf, sizeof buf, spec, v);
  return buf;
}

std::string list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return "[" + s + "]";
}

std::string triple(const Vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g)", v.x() + 0.0, v.y() + 0.0, v.z() + 0.0);  // no "-0"
  return buf;
}

std::string mount_text(const Vec3& xyz, const Vec3& rpy_deg) {
  return "xyz " + triple(xyz) + " m, rpy " + triple(rpy_deg) + " deg";
}

double angle_between(const Vec3& u, const Vec3& v) {
  const double nu = u.norm(), nv = v.norm();
  if (!(nu > 0.0) || !(nv > 0.0)) return M_PI;
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

Vec3 vec3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

std::string sample_where(std::size_t i, double t) {
  return "sample " + std::to_string(i) + " (t = " + fmt(t, "%.3f") + " s)";
}

// The arm and mount the document says it was solved for, against the controller's own.
void check_planned_for(const link::PlannedFor& planned, const arm::ArmModel& model, const Iso3& X_VB,
                       std::string_view name) {
  if (!planned.has_arm)
    fail(name, "arm", "missing: the controller cannot tell which arm the joints were solved for (its arm is '" +
                          model.name + "')");
  if (planned.arm != model.name)
    fail(name, "arm", "solved for the arm '" + planned.arm + "', this controller's arm is '" + model.name + "'");
  const arm::MountRecord own = arm::mount_record(X_VB);
  if (!planned.has_mount)
    fail(name, "mount", "missing: the controller cannot tell which mount the joints were solved for (its mount is " +
                            mount_text(own.xyz, own.rpy_deg) + ")");
  const Vec3 xyz = vec3(planned.mount_xyz), rpy = vec3(planned.mount_rpy_deg);
  const Iso3 X_VB_doc = arm::mount_pose(xyz.x(), xyz.y(), xyz.z(), rpy.x(), rpy.y(), rpy.z());
  const double offset = (X_VB_doc.translation() - X_VB.translation()).norm();
  const double turn = Eigen::AngleAxisd(X_VB_doc.linear().transpose() * X_VB.linear()).angle();
  if (offset > kMountPositionTolerance || turn > kMountAngleTolerance)
    fail(name, "mount",
         "solved for the mount " + mount_text(xyz, rpy) + ", this controller's arm is mounted at " +
             mount_text(own.xyz, own.rpy_deg) + " (" + fmt(offset * 1e3) + " mm and " + fmt(turn * kDeg) +
             " deg apart)");
}

ReceivedTrajectory check_joints(link::ReceivedDocument doc, std::string_view name, const TrajectoryChecks& checks) {
  const arm::ArmModel& model = checks.arm != nullptr ? *checks.arm : arm::paper_arm();
  check_planned_for(doc.planned_for, model, checks.X_VB, name);
  const std::vector<std::string> expected = model.joint_names();
  if (doc.joint_names != expected)
    fail(name, "joints", "the document's joints " + list(doc.joint_names) + " are not the controller's arm " +
                             (model.name.empty() ? "" : "'" + model.name + "' ") + list(expected));
  const auto dof = static_cast<Eigen::Index>(expected.size());
  const double slack = 1.0 + checks.validation.limit_margin;

  // The motion from q and t alone: nothing the file states about itself (its q̇, q̈ and
  // IK errors) is used.
  arm::JointTrajectory jt;
  jt.joint_names = expected;
  jt.samples.reserve(doc.setpoints.size());
  for (const link::Setpoint& sp : doc.setpoints) {
    arm::JointSample s;
    s.t = sp.t;
    s.q = Eigen::Map<const Eigen::VectorXd>(sp.q.data(), dof);
    jt.samples.push_back(std::move(s));
  }

  // Where q is first (position limits, the current joints), then how it moves.
  for (arm::JointSample& s : jt.samples) {
    s.qd = Eigen::VectorXd::Zero(dof);
    s.qdd = Eigen::VectorXd::Zero(dof);
  }
  if (const auto issue = arm::find_violation(model, jt, checks.validation)) fail(name, "", issue->message());
  // Continuity: no joint moves between two samples faster than its velocity limit allows
  // (a jump or a one-sample spike is named where it lands).
  for (std::size_t i = 1; i < jt.samples.size(); ++i) {
    const arm::JointSample& a = jt.samples[i - 1];
    const arm::JointSample& b = jt.samples[i];
    const double dt = b.t - a.t;
    for (Eigen::Index j = 0; j < dof; ++j) {
      const arm::ArmJoint& J = model.joints[static_cast<std::size_t>(j)];
      const double step = b.q[j] - a.q[j];
      const double rate = std::abs(step) / dt;
      if (rate > J.velocity * (1.0 + kContinuityMargin))
        fail(name, "",
             sample_where(i, b.t) + ": joint '" + J.name + "' moves " + fmt(step) + " " +
                 (J.type == arm::ArmJoint::Type::kPrismatic ? "m" : "rad") + " from sample " + std::to_string(i - 1) +
                 " in " + fmt(dt) + " s (" + fmt(rate) + " " +
                 (J.type == arm::ArmJoint::Type::kPrismatic ? "m/s" : "rad/s") + ", limit " + fmt(J.velocity) + ")");
    }
  }
  // Velocity and acceleration by the planner's own finite differences (arm::differentiate),
  // then every check of the arm stage's validation against the controller's model.
  arm::differentiate(jt);
  if (const auto issue = arm::find_violation(model, jt, checks.validation)) fail(name, "", issue->message());

  // The tool pose: forward kinematics of q on the controller's arm and mount, against the
  // planned tool pose where the document states it.
  const bool pose_task = doc.planned_for.task == "pose";
  ReceivedTrajectory out;
  out.format = std::move(doc.format);
  out.joint_names = std::move(doc.joint_names);
  out.setpoints = std::move(doc.setpoints);
  for (std::size_t i = 0; i < out.setpoints.size(); ++i) {
    link::Setpoint& sp = out.setpoints[i];
    const Iso3 X_VT = arm::forward_kinematics(model, checks.X_VB, jt.samples[i].q);
    const link::JointsSample& stated = doc.joints[i];
    if (stated.has_p) {
      const Vec3 p = vec3(stated.p_VT);
      const double miss = (X_VT.translation() - p).norm();
      if (!(miss <= checks.position_tolerance * slack))
        fail(name, "",
             sample_where(i, sp.t) + ": q puts the tool " + fmt(miss * 1e3) + " mm from the planned point p = " +
                 triple(p) + " m (forward kinematics on the controller's arm and mount; tolerance " +
                 fmt(checks.position_tolerance * 1e3) + " mm)");
    }
    if (stated.has_a) {
      const double off = angle_between(X_VT.linear().col(2), vec3(stated.a_V));
      if (!(off <= checks.angle_tolerance * slack))
        fail(name, "",
             sample_where(i, sp.t) + ": q points the tool " + fmt(off * kDeg) +
                 " deg away from the planned approach a (forward kinematics; tolerance " +
                 fmt(checks.angle_tolerance * kDeg) + " deg)");
    }
    if (pose_task && stated.has_n) {
      const double off = angle_between(X_VT.linear().col(0), vec3(stated.n_V));
      if (!(off <= checks.angle_tolerance * slack))
        fail(name, "",
             sample_where(i, sp.t) + ": q turns the tool " + fmt(off * kDeg) +
                 " deg away from the planned direction n (forward kinematics; tolerance " +
                 fmt(checks.angle_tolerance * kDeg) + " deg)");
    }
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

// A TIMED document: every point reachable by the controller's arm at its mount (the arm
// stage's IK, each sample seeded by the one before, as the planner solves it).
void check_timed_reach(const link::ReceivedDocument& doc, std::string_view name, const TrajectoryChecks& checks) {
  const arm::ArmModel& model = checks.arm != nullptr ? *checks.arm : arm::paper_arm();
  motion::TimedTrajectory timed;
  timed.samples.reserve(doc.setpoints.size());
  for (const link::Setpoint& sp : doc.setpoints) {
    motion::TimedSample s;
    s.t = sp.t;
    s.p = vec3(sp.p_VT);
    s.a = vec3(sp.a_V);
    s.n = vec3(sp.n_V);
    s.o = s.a.cross(s.n);
    timed.samples.push_back(s);
  }
  arm::SolveOptions solve;
  solve.ik.position_tolerance = checks.position_tolerance;
  solve.ik.angle_tolerance = checks.angle_tolerance;
  solve.q_current = checks.validation.q_current;
  const arm::JointTrajectory jt = arm::solve_joint_trajectory(model, checks.X_VB, timed, solve);
  for (std::size_t i = 0; i < jt.samples.size(); ++i) {
    const arm::JointSample& s = jt.samples[i];
    if (s.status == arm::IkStatus::kSolved) continue;
    fail(name, jsonio::element_path("samples", i),
         "the controller's arm '" + model.name + "' cannot reach p = " + triple(timed.samples[i].p) + " m (" +
             arm::to_string(s.status) + ": position off by " + fmt(s.position_error * 1e3) + " mm, approach by " +
             fmt(s.approach_error * kDeg) + " deg)");
  }
}

}  // namespace

ReceivedTrajectory check_trajectory(std::span<const std::uint8_t> document, std::string_view name,
                                    const TrajectoryChecks& checks) {
  link::ReceivedDocument doc = link::read_document(document, name);
  if (doc.format == link::kJointsFormat) return check_joints(std::move(doc), name, checks);
  link::check_tool_motion(doc, name);
  if (checks.timed_reach) check_timed_reach(doc, name, checks);
  ReceivedTrajectory out;
  out.format = std::move(doc.format);
  out.setpoints = std::move(doc.setpoints);
  out.duration_s = doc.duration_s;
  return out;
}

}  // namespace aimpath::link_checks
