#include "aimpath/link_checks/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/core/parallel_for.hpp"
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

motion::TimedTrajectory timed_of(const link::ReceivedDocument& doc) {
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
  return timed;
}

arm::SolveOptions solve_options(const TrajectoryChecks& checks) {
  arm::SolveOptions solve;
  solve.ik.position_tolerance = checks.position_tolerance;
  solve.ik.angle_tolerance = checks.angle_tolerance;
  solve.q_current = checks.validation.q_current;
  return solve;
}

// A TIMED document: every point reachable by the controller's arm at its mount (the arm
// stage's IK, each sample seeded by the one before, as the planner solves it). The
// reference: the planner's own solve, the judge of every refusal.
void check_timed_reach_by_planner(const motion::TimedTrajectory& timed, std::string_view name,
                                  const TrajectoryChecks& checks) {
  const arm::ArmModel& model = checks.arm != nullptr ? *checks.arm : arm::paper_arm();
  const arm::JointTrajectory jt = arm::solve_joint_trajectory(model, checks.X_VB, timed, solve_options(checks));
  for (std::size_t i = 0; i < jt.samples.size(); ++i) {
    const arm::JointSample& s = jt.samples[i];
    if (s.status == arm::IkStatus::kSolved) continue;
    fail(name, jsonio::element_path("samples", i),
         "the controller's arm '" + model.name + "' cannot reach p = " + triple(timed.samples[i].p) + " m (" +
             arm::to_string(s.status) + ": position off by " + fmt(s.position_error * 1e3) + " mm, approach by " +
             fmt(s.approach_error * kDeg) + " deg)");
  }
}

// The same judgment, fast: the planner's branch (chosen by the planner's rule), then along
// the samples one damped Newton step of the planner's IK from the previous sample's joints,
// kept when forward kinematics puts the tool within the IK's accept tolerances inside the
// joint limits (the planner's kSolved), else the planner's full local solve from the same
// seed. The samples are followed in `threads` segments, each after the first starting from
// the planner's converged solve at a sample of the branch's coarse pass. Every step is a
// point the arm reaches; the first point not reached stops it (the planner's solve then
// judges and names it). Arms of fewer than 6 joints (position + approach, as the planner's
// IK treats them); others: false without a verdict.
class ReachFollower {
 public:
  ReachFollower(const arm::ArmModel& model, const Iso3& X_VB, const arm::IkOptions& ik)
      : model_(model), X_VB_(X_VB), ik_(ik) {}

  // q_seed: the previous sample's joints (dof()); on true, q holds joints reaching t.
  bool step(const arm::IkTarget& t, const Eigen::VectorXd& q_seed, Eigen::VectorXd& q, arm::Jacobian& J) const {
    const Iso3 X = arm::forward_kinematics(model_, X_VB_, q_seed, J);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = t.p_VT - X.translation();
    const Vec3 a = X.linear().col(2);
    const Vec3 c = a.cross(t.a);
    const double s = c.norm();
    if (!(s > 1e-15)) {
      e.tail<3>().setZero();
      if (a.dot(t.a) < 0.0) return false;  // opposite: the full solve
    } else {
      e.tail<3>() = c * (std::atan2(s, a.dot(t.a)) / s);
    }
    const Mat3 P = Mat3::Identity() - a * a.transpose();
    J.bottomRows<3>() = P * J.bottomRows<3>();
    using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, arm::kMaxDof, arm::kMaxDof>;
    using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, arm::kMaxDof, 1>;
    MatN H = J.transpose() * J;
    H.diagonal().array() += 0.5 * e.squaredNorm() + ik_.damping;
    const VecN g = J.transpose() * e;
    const VecN dq = H.ldlt().solve(g);
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      const arm::ArmJoint& joint = model_.joints[static_cast<std::size_t>(i)];
      q[i] = std::clamp(q_seed[i] + dq[i], joint.lower, joint.upper);
    }
    if (!q.allFinite()) return false;
    const Iso3 Xn = arm::forward_kinematics(model_, X_VB_, q);
    const double position = (t.p_VT - Xn.translation()).norm();
    const Vec3 an = Xn.linear().col(2);
    const double approach = std::atan2(an.cross(t.a).norm(), an.dot(t.a));
    return position <= ik_.position_tolerance && approach <= ik_.angle_tolerance;
  }

  // Joints for every sample of [begin, end) from q (the joints at begin − 1), written to
  // out[i] when out is given. Returns how many samples were not reached (they keep the
  // planner's best miss and seed the next, as in the planner); stops at the first when
  // stop_at_first.
  std::size_t follow(const motion::TimedTrajectory& timed, std::size_t begin, std::size_t end, Eigen::VectorXd q,
                     std::vector<Eigen::VectorXd>* out, bool stop_at_first) const {
    Eigen::VectorXd next(q.size());
    arm::Jacobian J;
    std::size_t missed = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const motion::TimedSample& s = timed.samples[i];
      const arm::IkTarget target{s.p, s.a, s.n};
      if (!step(target, q, next, J)) {
        const arm::IkSolution sol = arm::solve_ik(model_, X_VB_, target, q, ik_);
        if (sol.status != arm::IkStatus::kSolved) {
          ++missed;
          if (stop_at_first) return missed;
        }
        next = sol.q;
      }
      q.swap(next);
      if (out != nullptr) (*out)[i] = q;
    }
    return missed;
  }

 private:
  const arm::ArmModel& model_;
  const Iso3& X_VB_;
  const arm::IkOptions& ik_;
};

// True when every point of timed is reached along the planner's branch (see ReachFollower);
// false when one is not or the arm has 6 joints or more: the planner's solve judges then.
bool timed_reach_by_newton_steps(const motion::TimedTrajectory& timed, const TrajectoryChecks& checks) {
  const arm::ArmModel& model = checks.arm != nullptr ? *checks.arm : arm::paper_arm();
  // Six or more joints: the planner's IK judges the full frame (roll too).
  if (model.dof() == 0 || model.dof() >= 6 || timed.samples.empty()) return false;
  const arm::SolveOptions solve = solve_options(checks);
  const ReachFollower follower(model, checks.X_VB, solve.ik);
  const std::size_t n = timed.samples.size();
  const motion::TimedSample& s0 = timed.samples.front();
  const arm::IkTarget target0{s0.p, s0.a, s0.n};

  // The first sample's branch, by arm::solve_joint_trajectory's rule.
  std::vector<arm::IkSolution> branches;
  if (solve.q_current) {
    if (static_cast<std::size_t>(solve.q_current->size()) != model.dof() || !solve.q_current->allFinite())
      return false;  // the planner's solve refuses it with its message
    arm::IkSolution first = arm::solve_ik(model, checks.X_VB, target0, *solve.q_current, solve.ik);
    if (first.status != arm::IkStatus::kSolved)
      first = arm::solve_ik_global(model, checks.X_VB, target0, *solve.q_current, solve.ik);
    branches.push_back(std::move(first));
  } else {
    branches = arm::solve_ik_branches(model, checks.X_VB, target0, arm::home(model), solve.ik);
  }
  if (branches.empty() || branches.front().status != arm::IkStatus::kSolved) return false;

  // Coarse passes (every stride-th sample) of each branch, scored as the planner scores
  // them: unreached samples first, then the largest ratio of |q̇| and sqrt|q̈| to the limits.
  const std::size_t stride = std::max<std::size_t>(1, n / 400);
  std::vector<std::size_t> coarse;
  for (std::size_t i = 0; i < n; i += stride) coarse.push_back(i);
  if (coarse.back() != n - 1) coarse.push_back(n - 1);
  motion::TimedTrajectory coarse_timed;
  coarse_timed.samples.reserve(coarse.size());
  for (std::size_t i : coarse) coarse_timed.samples.push_back(timed.samples[i]);
  const std::size_t candidates = branches.size() == 1 ? 1 : std::min<std::size_t>(branches.size(), 16);
  std::vector<arm::JointTrajectory> passes(candidates);
  std::vector<std::size_t> missed(candidates, 0);
  std::vector<double> ratios(candidates, 0.0);
  parallel_for(candidates, checks.threads, 1, [&](std::size_t b) {
    std::vector<Eigen::VectorXd> q(coarse.size());
    q[0] = branches[b].q;
    missed[b] = follower.follow(coarse_timed, 1, coarse.size(), branches[b].q, &q, false);
    arm::JointTrajectory& jt = passes[b];
    jt.samples.resize(coarse.size());
    for (std::size_t k = 0; k < coarse.size(); ++k) {
      jt.samples[k].t = coarse_timed.samples[k].t;
      jt.samples[k].q = std::move(q[k]);
    }
    arm::differentiate(jt);
    double ratio = 0.0;
    for (const arm::JointSample& s : jt.samples)
      for (std::size_t j = 0; j < model.dof(); ++j) {
        ratio = std::max(ratio, std::abs(s.qd[j]) / model.joints[j].velocity);
        ratio = std::max(ratio, std::sqrt(std::abs(s.qdd[j]) / model.joints[j].acceleration));
      }
    ratios[b] = std::isfinite(ratio) ? ratio : 1e300;
  });
  std::size_t best = 0;
  for (std::size_t b = 1; b < candidates; ++b)
    if (missed[b] < missed[best] || (missed[b] == missed[best] && ratios[b] < ratios[best] * 0.999)) best = b;
  // The winner misses a coarse sample: a refusal, the planner's to word.
  if (missed[best] != 0) return false;

  // Every sample along the winner, in segments starting at coarse samples.
  const unsigned segments = std::max(1u, std::min<unsigned>(checks.threads, static_cast<unsigned>(coarse.size())));
  std::vector<std::size_t> starts(segments + 1, n);
  starts[0] = 0;
  for (unsigned k = 1; k < segments; ++k) starts[k] = coarse[coarse.size() * k / segments];
  std::vector<char> ok(segments, 0);
  parallel_for(segments, checks.threads, 1, [&](std::size_t k) {
    if (k == 0) {
      ok[k] = follower.follow(timed, 1, starts[1], branches[best].q, nullptr, true) == 0;
      return;
    }
    const std::size_t m = starts[k];
    const std::size_t c = static_cast<std::size_t>(std::find(coarse.begin(), coarse.end(), m) - coarse.begin());
    const motion::TimedSample& s = timed.samples[m];
    const arm::IkSolution at =
        arm::solve_ik(model, checks.X_VB, arm::IkTarget{s.p, s.a, s.n}, passes[best].samples[c].q, solve.ik);
    ok[k] = at.status == arm::IkStatus::kSolved && follower.follow(timed, m + 1, starts[k + 1], at.q, nullptr, true) == 0;
  });
  return std::all_of(ok.begin(), ok.end(), [](char v) { return v != 0; });
}

// True when the fast path accepted; else the planner's solve judged (and accepted).
bool check_timed_reach(const link::ReceivedDocument& doc, std::string_view name, const TrajectoryChecks& checks) {
  const motion::TimedTrajectory timed = timed_of(doc);
  if (checks.timed_reach_fast && timed_reach_by_newton_steps(timed, checks)) return true;
  check_timed_reach_by_planner(timed, name, checks);
  return false;
}

}  // namespace

ReceivedTrajectory check_trajectory(std::span<const std::uint8_t> document, std::string_view name,
                                    const TrajectoryChecks& checks) {
  link::ReceivedDocument doc = link::read_document(document, name);
  if (doc.format == link::kJointsFormat) return check_joints(std::move(doc), name, checks);
  link::check_tool_motion(doc, name);
  const bool fast = checks.timed_reach && check_timed_reach(doc, name, checks);
  ReceivedTrajectory out;
  out.reached_by_newton_steps = fast;
  out.format = std::move(doc.format);
  out.setpoints = std::move(doc.setpoints);
  out.duration_s = doc.duration_s;
  return out;
}

}  // namespace aimpath::link_checks
