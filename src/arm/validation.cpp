#include "aimpath/arm/validation.hpp"

#include <cmath>
#include <cstdio>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"

namespace aimpath::arm {
namespace {

std::string fmt(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits + 1, v);
  return buf;
}

const char* unit(const ArmJoint& j, int order) {
  const bool rev = j.type == ArmJoint::Type::kRevolute;
  static const char* r[] = {"rad", "rad/s", "rad/s^2"};
  static const char* p[] = {"m", "m/s", "m/s^2"};
  return rev ? r[order] : p[order];
}

}  // namespace

std::string ValidationIssue::message() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, "sample %zu (t = %.3f s): ", index, t);
  return buf + reason;
}

std::optional<ValidationIssue> find_violation(const ArmModel& model, const JointTrajectory& tr,
                                              const ValidationOptions& options) {
  using Kind = ValidationIssue::Kind;
  const std::size_t n = model.dof();
  const double slack = 1.0 + options.limit_margin;
  auto issue = [&](Kind kind, std::size_t i, std::string reason) {
    return ValidationIssue{kind, i, tr.samples[i].t, std::move(reason)};
  };
  if (tr.samples.empty()) return ValidationIssue{Kind::kTime, 0, 0.0, "no samples"};
  for (std::size_t i = 0; i < tr.samples.size(); ++i) {
    const JointSample& s = tr.samples[i];
    if (static_cast<std::size_t>(s.q.size()) != n || static_cast<std::size_t>(s.qd.size()) != n ||
        static_cast<std::size_t>(s.qdd.size()) != n)
      return issue(Kind::kNotFinite, i, "expected " + std::to_string(n) + " joint values");
    if (!std::isfinite(s.t) || !s.q.allFinite() || !s.qd.allFinite() || !s.qdd.allFinite() ||
        !std::isfinite(s.position_error) || !std::isfinite(s.approach_error))
      return issue(Kind::kNotFinite, i, "value not finite");
    if (i > 0 && !(s.t > tr.samples[i - 1].t)) return issue(Kind::kTime, i, "time not strictly increasing");
    if (s.status != IkStatus::kSolved) {
      return issue(Kind::kUnreachable, i,
                   "tool pose not reachable (" + to_string(s.status) + "): position off by " +
                       fmt(s.position_error * 1e3) + " mm, approach by " + fmt(s.approach_error * 180 / M_PI) + " deg");
    }
    if (i == 0 && options.q_current) {
      for (std::size_t j = 0; j < n; ++j) {
        const double d = std::abs(s.q[j] - (*options.q_current)[j]);
        if (d > options.current_tolerance)
          return issue(Kind::kCurrent, i,
                       "joint '" + model.joints[j].name + "' starts " + fmt(d) + " " + unit(model.joints[j], 0) +
                           " from the current position (tolerance " + fmt(options.current_tolerance) + ")");
      }
    }
    for (std::size_t j = 0; j < n; ++j) {
      const ArmJoint& J = model.joints[j];
      const double range = std::max(1.0, std::abs(J.upper - J.lower));
      if (s.q[j] < J.lower - options.limit_margin * range || s.q[j] > J.upper + options.limit_margin * range)
        return issue(Kind::kPosition, i,
                     "joint '" + J.name + "' position " + fmt(s.q[j]) + " " + unit(J, 0) + " outside [" + fmt(J.lower) +
                         ", " + fmt(J.upper) + "]");
      if (std::abs(s.qd[j]) > J.velocity * slack)
        return issue(Kind::kVelocity, i,
                     "joint '" + J.name + "' velocity " + fmt(std::abs(s.qd[j])) + " " + unit(J, 1) + " exceeds " +
                         fmt(J.velocity));
      if (std::abs(s.qdd[j]) > J.acceleration * slack)
        return issue(Kind::kAcceleration, i,
                     "joint '" + J.name + "' acceleration " + fmt(std::abs(s.qdd[j])) + " " + unit(J, 2) +
                         " exceeds " + fmt(J.acceleration));
    }
  }
  return std::nullopt;
}

void validate(const ArmModel& model, const JointTrajectory& trajectory, const ValidationOptions& options) {
  if (const auto issue = find_violation(model, trajectory, options)) throw ProcessingError(issue->message());
}

double limit_ratio(const ArmModel& model, const JointTrajectory& trajectory) {
  double r = 0.0;
  for (const JointSample& s : trajectory.samples) {
    for (std::size_t j = 0; j < model.dof() && j < static_cast<std::size_t>(s.qd.size()); ++j) {
      r = std::max(r, std::abs(s.qd[j]) / model.joints[j].velocity);
      r = std::max(r, std::sqrt(std::abs(s.qdd[j]) / model.joints[j].acceleration));
    }
  }
  return r;
}

SlowDownResult slow_down(const ArmModel& model, const Iso3& X_VB, const motion::TimedTrajectory& timed,
                         const SolveOptions& options) {
  SlowDownResult out;
  out.timed = timed;
  out.joints = solve_joint_trajectory(model, X_VB, timed, options);
  for (int round = 0; round < 8; ++round) {
    // Slower does not make an unreachable sample reachable: leave that to validate().
    bool all_solved = true;
    for (const JointSample& s : out.joints.samples) all_solved = all_solved && s.status == IkStatus::kSolved;
    if (!all_solved) break;
    const double ratio = limit_ratio(model, out.joints);
    if (!(ratio > 1.0) || !std::isfinite(ratio)) break;
    const double k = 0.97 / ratio;
    // Slower than 1 % of the planned speed cannot be the answer (an unreachable sample
    // makes q jump): leave it to validate().
    if (out.factor * k < 0.01) break;
    out.factor *= k;
    out.timed = motion::time_scale(timed, out.factor);
    out.joints = solve_joint_trajectory(model, X_VB, out.timed, options);
    out.rounds = round + 1;
  }
  return out;
}

}  // namespace aimpath::arm
