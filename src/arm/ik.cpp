#include "aimpath/arm/ik.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

#include "aimpath/arm/kinematics.hpp"
#include "chain.hpp"

namespace aimpath::arm {
namespace {

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

struct Errors {
  Eigen::Matrix<double, 6, 1> e;
  double position = 0, approach = 0, roll = 0;
};

Errors errors_of(const Iso3& X, const IkTarget& t, bool full_frame) {
  Errors r;
  const Vec3 p = X.translation();
  const Vec3 n = X.linear().col(0), a = X.linear().col(2);
  r.e.head<3>() = t.p_VT - p;
  if (full_frame) {
    const Mat3 R = X.linear();
    Mat3 Rt;
    Rt.col(0) = t.n;
    Rt.col(2) = t.a;
    Rt.col(1) = t.a.cross(t.n);
    const Eigen::AngleAxisd err(Rt * R.transpose());
    r.e.tail<3>() = err.axis() * err.angle();
  } else {
    const Vec3 c = a.cross(t.a);
    const double s = c.norm();
    r.e.tail<3>() = s > 1e-15 ? Vec3(c * (angle_between(a, t.a) / s)) : Vec3::Zero();
    if (s <= 1e-15 && a.dot(t.a) < 0) {  // opposite: any axis ⟂ a
      const Vec3 helper = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
      r.e.tail<3>() = (helper - helper.dot(a) * a).normalized() * M_PI;
    }
  }
  r.position = r.e.head<3>().norm();
  r.approach = angle_between(a, t.a);
  // Roll residual: angle from n(q) to the target n, both projected ⟂ a(q).
  Vec3 nt = t.n - t.n.dot(a) * a;
  r.roll = nt.norm() > 1e-12 ? angle_between(n, nt.normalized()) : 0.0;
  return r;
}

bool at_limit(const ArmModel& m, const Eigen::VectorXd& q) {
  for (std::size_t i = 0; i < m.dof(); ++i)
    if (q[i] <= m.joints[i].lower + 1e-9 || q[i] >= m.joints[i].upper - 1e-9) return true;
  return false;
}

}  // namespace

std::string to_string(IkStatus status) {
  switch (status) {
    case IkStatus::kSolved: return "solved";
    case IkStatus::kJointLimit: return "joint limit";
    case IkStatus::kUnreachable: return "unreachable";
  }
  return "unknown";
}

Eigen::VectorXd home(const ArmModel& model) { return model.clamp(Eigen::VectorXd::Zero(model.dof())); }

IkSolution solve_ik(const ArmModel& model, const Iso3& X_VB, const IkTarget& target,
                    const Eigen::VectorXd& q_seed, const IkOptions& options) {
  using detail::MatN;
  using detail::VecN;
  const bool full = model.dof() >= 6;
  const int n = static_cast<int>(model.dof());
  auto clamp = [&](VecN& q) {
    for (int i = 0; i < n; ++i) q[i] = std::clamp(q[i], model.joints[i].lower, model.joints[i].upper);
  };
  VecN q = q_seed;
  clamp(q);
  Jacobian J(6, n), Jn(6, n);
  Iso3 X = detail::chain<true>(model, X_VB, q, &J);
  Errors err = errors_of(X, target, full);
  double E = 0.5 * err.e.squaredNorm();
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    if (err.position < options.converge && err.approach < options.converge &&
        (!full || err.roll < options.converge))
      break;
    Jacobian Jt = J;
    if (!full) {
      // Only the approach axis is a task: the angular rows projected ⟂ a(q).
      const Vec3 a = X.linear().col(2);
      const Mat3 P = Mat3::Identity() - a * a.transpose();
      Jt.bottomRows<3>() = P * J.bottomRows<3>();
    }
    MatN H = Jt.transpose() * Jt;
    H.diagonal().array() += E + options.damping;
    const VecN g = Jt.transpose() * err.e;
    VecN dq = H.ldlt().solve(g);
    // Accept the step if it lowers the error; else halve it (bounded).
    bool improved = false;
    for (int h = 0; h < 6; ++h) {
      VecN qn = q + dq;
      clamp(qn);
      const Iso3 Xn = detail::chain<true>(model, X_VB, qn, &Jn);
      const Errors en = errors_of(Xn, target, full);
      const double En = 0.5 * en.e.squaredNorm();
      if (En < E) {
        q = qn;
        X = Xn;
        J = Jn;
        err = en;
        E = En;
        improved = true;
        break;
      }
      dq *= 0.5;
    }
    if (!improved) break;
  }
  IkSolution sol;
  sol.q = q;
  sol.iterations = it;
  // Checked by forward kinematics, from scratch.
  const Errors check = errors_of(forward_kinematics(model, X_VB, sol.q), target, full);
  sol.position_error = check.position;
  sol.approach_error = check.approach;
  sol.roll_residual = check.roll;
  const bool ok = check.position <= options.position_tolerance && check.approach <= options.angle_tolerance &&
                  (!full || check.roll <= options.angle_tolerance) && sol.q.allFinite();
  sol.status = ok ? IkStatus::kSolved : (at_limit(model, sol.q) ? IkStatus::kJointLimit : IkStatus::kUnreachable);
  return sol;
}

namespace {

// Runs visit(solution) for q_ref and every grid seed: 3 values per joint for the first
// three joints, 2 for the next three (at most 3·3·3·2·2·2 = 216 seeds), the rest at q_ref.
template <typename Visit>
void for_each_seed_solution(const ArmModel& model, const Iso3& X_VB, const IkTarget& target,
                            const Eigen::VectorXd& q_ref, const IkOptions& options, Visit visit) {
  const std::size_t n = model.dof();
  visit(solve_ik(model, X_VB, target, q_ref, options));
  std::vector<int> levels(n, 1);
  for (std::size_t i = 0; i < n && i < 6; ++i) levels[i] = i < 3 ? 3 : 2;
  std::size_t total = 1;
  for (int l : levels) total *= static_cast<std::size_t>(l);
  for (std::size_t code = 0; code < total; ++code) {
    Eigen::VectorXd seed = q_ref;
    std::size_t c = code;
    for (std::size_t i = 0; i < n; ++i) {
      const int l = levels[i];
      if (l == 1) continue;
      const int k = static_cast<int>(c % l);
      c /= l;
      const ArmJoint& j = model.joints[i];
      const double lo = std::max(j.lower, -M_PI), hi = std::min(j.upper, M_PI);
      seed[i] = lo + (hi - lo) * (k + 0.5) / l;
    }
    visit(solve_ik(model, X_VB, target, seed, options));
  }
}

}  // namespace

std::vector<IkSolution> solve_ik_branches(const ArmModel& model, const Iso3& X_VB, const IkTarget& target,
                                          const Eigen::VectorXd& q_ref, const IkOptions& options) {
  std::vector<IkSolution> out;
  for_each_seed_solution(model, X_VB, target, q_ref, options, [&](IkSolution s) {
    if (s.status != IkStatus::kSolved) return;
    for (const IkSolution& o : out)
      if ((o.q - s.q).cwiseAbs().maxCoeff() < 1e-3) return;
    out.push_back(std::move(s));
  });
  std::sort(out.begin(), out.end(), [&](const IkSolution& a, const IkSolution& b) {
    return (a.q - q_ref).norm() < (b.q - q_ref).norm();
  });
  return out;
}

IkSolution solve_ik_global(const ArmModel& model, const Iso3& X_VB, const IkTarget& target,
                           const Eigen::VectorXd& q_ref, const IkOptions& options) {
  IkSolution best;
  bool first = true;
  const auto distance = [&](const Eigen::VectorXd& q) { return (q - q_ref).norm(); };
  auto better = [&](const IkSolution& a, const IkSolution& b) {  // is a better than b
    const bool sa = a.status == IkStatus::kSolved, sb = b.status == IkStatus::kSolved;
    if (sa != sb) return sa;
    if (sa) return distance(a.q) < distance(b.q);
    return a.position_error + 0.1 * a.approach_error < b.position_error + 0.1 * b.approach_error;
  };
  for_each_seed_solution(model, X_VB, target, q_ref, options, [&](IkSolution s) {
    if (first || better(s, best)) best = std::move(s);
    first = false;
  });
  return best;
}

}  // namespace aimpath::arm
