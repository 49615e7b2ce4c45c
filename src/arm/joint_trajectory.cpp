#include "aimpath/arm/joint_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "aimpath/core/error.hpp"

namespace aimpath::arm {

namespace {

// IK along the samples from the first sample's solution: each sample seeded by the one before.
JointTrajectory follow(const ArmModel& model, const Iso3& X_VB, const motion::TimedTrajectory& timed,
                       const IkSolution& first, const IkOptions& options);

// How well a joint trajectory fits the arm: unsolved (or colliding) samples first, then the
// largest ratio of |q̇| and sqrt|q̈| to their limits.
std::pair<std::size_t, double> score(const ArmModel& model, const JointTrajectory& tr, const SolveOptions& options) {
  std::size_t unsolved = 0;
  double ratio = 0.0;
  for (const JointSample& s : tr.samples) {
    if (s.status != IkStatus::kSolved || (options.collision_free && !options.collision_free(s.q))) ++unsolved;
    for (std::size_t j = 0; j < model.dof(); ++j) {
      ratio = std::max(ratio, std::abs(s.qd[j]) / model.joints[j].velocity);
      ratio = std::max(ratio, std::sqrt(std::abs(s.qdd[j]) / model.joints[j].acceleration));
    }
  }
  if (!std::isfinite(ratio)) ratio = 1e300;
  return {unsolved, ratio};
}

// The approach and retreat lines are judged at about this spacing (m), at least
// kMinLineSamples and at most kMaxLineSamples samples each: a link entering an obstacle
// or the arm pressing a limit on the way down shows at that spacing.
constexpr double kLineSpacing = 5e-3;
constexpr std::size_t kMinLineSamples = 3, kMaxLineSamples = 21;

// Unsolved (at a joint limit, out of reach) or colliding samples of the line from pose's
// p − standoff·a to p (retreat: from p back to it), solved as with_approach_and_retreat
// solves it: its first sample from q_seed (the path's joints there; the global solve when
// that fails), each next from the one before.
std::size_t line_misses(const ArmModel& model, const Iso3& X_VB, const motion::TimedSample& pose,
                        const Eigen::VectorXd& q_seed, bool retreat, const SolveOptions& options) {
  const std::size_t m = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(options.standoff / kLineSpacing)) + 1, kMinLineSamples, kMaxLineSamples);
  std::size_t misses = 0;
  Eigen::VectorXd q = q_seed;
  for (std::size_t k = 0; k < m; ++k) {
    const double f = double(k) / double(m - 1);  // 0 .. 1 from the line's start
    const double out = retreat ? f : 1.0 - f;    // how far out along −a, as a fraction
    const IkTarget target{pose.p - out * options.standoff * pose.a, pose.a, pose.n};
    IkSolution sol = solve_ik(model, X_VB, target, q, options.ik);
    if (k == 0 && sol.status != IkStatus::kSolved) sol = solve_ik_global(model, X_VB, target, q_seed, options.ik);
    q = sol.q;
    if (sol.status != IkStatus::kSolved || (options.collision_free && !options.collision_free(sol.q))) ++misses;
  }
  return misses;
}

}  // namespace

JointTrajectory solve_joint_trajectory(const ArmModel& model, const Iso3& X_VB,
                                       const motion::TimedTrajectory& timed, const SolveOptions& options) {
  const std::size_t n = model.dof();
  if (options.q_current) {
    if (static_cast<std::size_t>(options.q_current->size()) != n)
      throw InputError("current joints: expected " + std::to_string(n) + " values, found " +
                       std::to_string(options.q_current->size()));
    if (!options.q_current->allFinite()) throw InputError("current joints: not finite");
  }
  if (!std::isfinite(options.standoff) || options.standoff < 0.0)
    throw InputError("solve: the approach's standoff must be finite and >= 0, got " + std::to_string(options.standoff));
  if (timed.samples.empty()) {
    JointTrajectory empty;
    empty.joint_names = model.joint_names();
    return empty;
  }
  const motion::TimedSample& s0 = timed.samples.front();
  const IkTarget target0{s0.p, s0.a, s0.n};
  if (options.q_current) {
    // The arm is where it is: the branch nearest its joints.
    IkSolution first = solve_ik(model, X_VB, target0, *options.q_current, options.ik);
    if (first.status != IkStatus::kSolved) first = solve_ik_global(model, X_VB, target0, *options.q_current, options.ik);
    return follow(model, X_VB, timed, first, options.ik);
  }
  // Free to choose: every branch of the first sample is followed, and the one that fits
  // the arm best wins (fewest unsolved or colliding samples, of the approach and retreat
  // too, then the lowest limit ratio; ties to the branch nearest home). A branch that
  // passes near a wrist singularity loses.
  const std::vector<IkSolution> branches = solve_ik_branches(model, X_VB, target0, home(model), options.ik);
  if (branches.empty())
    return follow(model, X_VB, timed, solve_ik_global(model, X_VB, target0, home(model), options.ik), options.ik);
  if (branches.size() == 1) return follow(model, X_VB, timed, branches[0], options.ik);
  // Branches are compared on at most ~400 samples (every k-th: the joints' rates and
  // singular passages show at that spacing too), then the winner is followed in full.
  motion::TimedTrajectory coarse;
  const std::size_t stride = std::max<std::size_t>(1, timed.samples.size() / 400);
  for (std::size_t i = 0; i < timed.samples.size(); i += stride) coarse.samples.push_back(timed.samples[i]);
  if (coarse.samples.back().t != timed.samples.back().t) coarse.samples.push_back(timed.samples.back());
  std::size_t best = 0;
  std::pair<std::size_t, double> best_score{0, 0.0};
  for (std::size_t b = 0; b < branches.size() && b < 16; ++b) {
    const JointTrajectory followed = follow(model, X_VB, coarse, branches[b], options.ik);
    auto sc = score(model, followed, options);
    if (options.standoff > 0.0) {
      sc.first += line_misses(model, X_VB, coarse.samples.front(), followed.samples.front().q, false, options);
      sc.first += line_misses(model, X_VB, coarse.samples.back(), followed.samples.back().q, true, options);
    }
    if (b == 0 || sc.first < best_score.first || (sc.first == best_score.first && sc.second < best_score.second * 0.999)) {
      best = b;
      best_score = sc;
    }
  }
  return follow(model, X_VB, timed, branches[best], options.ik);
}

namespace {

JointTrajectory follow(const ArmModel& model, const Iso3& X_VB, const motion::TimedTrajectory& timed,
                       const IkSolution& first, const IkOptions& options) {
  JointTrajectory out;
  out.joint_names = model.joint_names();
  out.samples.reserve(timed.samples.size());
  Eigen::VectorXd q_prev;
  for (std::size_t i = 0; i < timed.samples.size(); ++i) {
    const motion::TimedSample& s = timed.samples[i];
    const IkSolution sol = i == 0 ? first : solve_ik(model, X_VB, IkTarget{s.p, s.a, s.n}, q_prev, options);
    q_prev = sol.q;
    JointSample js;
    js.t = s.t;
    js.q = sol.q;
    js.position_error = sol.position_error;
    js.approach_error = sol.approach_error;
    js.roll_residual = sol.roll_residual;
    js.status = sol.status;
    js.target = IkTarget{s.p, s.a, s.n};
    js.phase = s.phase;
    out.samples.push_back(std::move(js));
  }
  differentiate(out);
  return out;
}

// Derivative of f on a non-uniform grid: central second-order inside, one-sided
// second-order at the ends (first order with two samples).
void derive(const std::vector<double>& t, const std::vector<Eigen::VectorXd>& f, std::vector<Eigen::VectorXd>& df) {
  const std::size_t m = t.size();
  df.assign(m, Eigen::VectorXd::Zero(f.empty() ? 0 : f[0].size()));
  if (m < 2) return;
  if (m == 2) {
    df[0] = df[1] = (f[1] - f[0]) / (t[1] - t[0]);
    return;
  }
  for (std::size_t i = 1; i + 1 < m; ++i) {
    const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
    df[i] = (-h1 / (h0 * (h0 + h1))) * f[i - 1] + ((h1 - h0) / (h0 * h1)) * f[i] + (h0 / (h1 * (h0 + h1))) * f[i + 1];
  }
  {
    const double h0 = t[1] - t[0], h1 = t[2] - t[1];
    df[0] = (-(2 * h0 + h1) / (h0 * (h0 + h1))) * f[0] + ((h0 + h1) / (h0 * h1)) * f[1] - (h0 / (h1 * (h0 + h1))) * f[2];
  }
  {
    const std::size_t k = m - 1;
    const double h1 = t[k] - t[k - 1], h0 = t[k - 1] - t[k - 2];
    df[k] = (h1 / (h0 * (h0 + h1))) * f[k - 2] - ((h0 + h1) / (h0 * h1)) * f[k - 1] + ((2 * h1 + h0) / (h1 * (h0 + h1))) * f[k];
  }
}

}  // namespace

void differentiate(JointTrajectory& trajectory) {
  auto& s = trajectory.samples;
  std::vector<double> t(s.size());
  std::vector<Eigen::VectorXd> q(s.size()), qd, qdd;
  for (std::size_t i = 0; i < s.size(); ++i) {
    t[i] = s[i].t;
    q[i] = s[i].q;
  }
  derive(t, q, qd);
  derive(t, qd, qdd);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s[i].qd = qd[i];
    s[i].qdd = qdd[i];
  }
}

}  // namespace aimpath::arm
