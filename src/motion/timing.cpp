#include "aimpath/motion/timing.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::motion {
namespace {

constexpr double kMaxSamples = kMaxTimedSamples;
// Arc-length table step: fine enough that the speed profile resolves curves (1 mm), and
// at least 4 table steps per controller step.
constexpr double kMaxTableStep = 1e-3;

std::string shown(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

void check_positive(double v, const char* what) {
  if (!std::isfinite(v) || v <= 0.0) throw InputError(std::string(what) + " must be finite and > 0");
}

// The largest x1 = v² at the far end of a step of length ds from x0 = v² (curvatures k0,
// k1 at its ends) with one tangential acceleration a = (x1 − x0) / (2 ds) >= 0 such that
// a² + (x κ)² <= A² at both ends and a <= a_t; x0 itself when none is (the other pass
// slows it). On a straight step (κ = 0) this is x0 + 2 min(A, a_t) ds, the trapezoid.
double next_v2(double x0, double k0, double k1, double ds, double A, double a_t) {
  const double n0 = x0 * k0;
  if (n0 >= A) return x0;
  double a = std::sqrt(A * A - n0 * n0);
  // (1 + d²k1²) a² + 2 x0 k1² d a + x0² k1² − A² <= 0, d = 2 ds: the larger root.
  const double d = 2.0 * ds, c2 = k1 * k1;
  const double q = 1.0 + d * d * c2;
  const double disc = A * A * q - x0 * x0 * c2;
  if (disc <= 0.0) return x0;
  a = std::min({a, (std::sqrt(disc) - x0 * c2 * d) / q, a_t});
  return x0 + d * std::max(0.0, a);
}

}  // namespace

const char* to_string(Phase phase) {
  switch (phase) {
    case Phase::kTransit: return "transit";
    case Phase::kApproach: return "approach";
    case Phase::kPath: return "path";
    case Phase::kRetreat: return "retreat";
  }
  return "path";
}

std::optional<Phase> parse_phase(std::string_view name) {
  for (const Phase p : {Phase::kTransit, Phase::kApproach, Phase::kPath, Phase::kRetreat})
    if (name == to_string(p)) return p;
  return std::nullopt;
}

TimedSample sample_at(const SmoothPath& path, double u, double s, double t, double speed) {
  const PathPose pose = path.evaluate(u);
  TimedSample out;
  out.t = t;
  out.s = s;
  out.p = pose.p;
  const double dn = pose.dp_du.norm();
  out.v = dn > 0.0 ? Vec3(pose.dp_du * (speed / dn)) : Vec3::Zero();
  out.a = pose.a;
  out.n = pose.n;
  out.o = pose.o;
  out.speed = speed;
  return out;
}

namespace {

// The speed profile on the arc-length table: u, s, curvature and v at the entries, with
// constant tangential acceleration between them, and the times t at the entries.
struct Profile {
  std::size_t M = 0;
  std::vector<double> uu, ss, vv, kk, tt;
  // du/ds at the entries, for the jerk-limited timing (u(s) then a cubic Hermite, C¹:
  // linear u(s) makes the tool's speed jump at every entry by the step's change of |C'|,
  // which the jerk would see); empty: u(s) linear.
  std::vector<double> du_ds;
  std::vector<double> v_jerk;  // m/s, the jerk limit's speed cap at the entries; empty: none

  double T() const { return tt[M]; }
  // The table step holding time t (tt[j] <= t < tt[j+1], clamped).
  std::size_t step_at(double t) const {
    const auto it = std::upper_bound(tt.begin(), tt.end(), t);
    const std::size_t j = it == tt.begin() ? 0 : static_cast<std::size_t>(it - tt.begin()) - 1;
    return std::min(j, M - 1);
  }
  double accel(std::size_t j) const {
    const double ds = ss[j + 1] - ss[j];
    return ds > 0.0 ? (vv[j + 1] * vv[j + 1] - vv[j] * vv[j]) / (2.0 * ds) : 0.0;
  }
  // The tangential acceleration at time t: its table step's, 0 at rest before 0 and after T.
  double accel_at(double t) const { return t <= 0.0 || t >= T() ? 0.0 : accel(step_at(t)); }
  // Arc length and speed at time t (before 0: at rest at the start; after T: at the end).
  void at(double t, double& s, double& v) const {
    if (t <= 0.0) {
      s = 0.0;
      v = 0.0;
      return;
    }
    if (t >= T()) {
      s = ss[M];
      v = 0.0;
      return;
    }
    const std::size_t j = step_at(t);
    const double acc = accel(j);
    const double tau = std::clamp(t - tt[j], 0.0, tt[j + 1] - tt[j]);
    s = std::min(ss[j + 1], ss[j] + vv[j] * tau + 0.5 * acc * tau * tau);
    v = std::max(0.0, vv[j] + acc * tau);
  }
  // u at arc length s, linear in the table step (cubic Hermite with du_ds when it is set).
  double u_at(double s) const {
    const auto it = std::upper_bound(ss.begin(), ss.end(), s);
    const std::size_t j = std::min(M - 1, it == ss.begin() ? 0 : static_cast<std::size_t>(it - ss.begin()) - 1);
    const double ds = ss[j + 1] - ss[j];
    const double f = ds > 0.0 ? std::clamp((s - ss[j]) / ds, 0.0, 1.0) : 0.0;
    if (du_ds.empty()) return uu[j] + f * (uu[j + 1] - uu[j]);
    const double f2 = f * f, f3 = f2 * f;
    return (2 * f3 - 3 * f2 + 1) * uu[j] + (f3 - 2 * f2 + f) * ds * du_ds[j] + (3 * f2 - 2 * f3) * uu[j + 1] +
           (f3 - f2) * ds * du_ds[j + 1];
  }
  double kappa_at(double s) const {
    const auto it = std::upper_bound(ss.begin(), ss.end(), s);
    const std::size_t j = std::min(M - 1, it == ss.begin() ? 0 : static_cast<std::size_t>(it - ss.begin()) - 1);
    return std::max(kk[j], kk[j + 1]);
  }
};

// The third derivative of the cubic spline at u: C'' is linear within a knot span, so
// its difference across the span's middle half is exact.
Vec3 third_derivative(const BSpline& spline, double u) {
  const auto& k = spline.knots;
  auto it = std::upper_bound(k.begin(), k.end(), u);
  if (it == k.end()) it = std::prev(it);
  while (it != k.begin() && *std::prev(it) == *it) --it;  // u at u_max: the last span
  if (it == k.begin()) return Vec3::Zero();
  const double lo = *std::prev(it), hi = *it;
  if (!(hi > lo)) return Vec3::Zero();
  double a[9], b[9];
  spline.evaluate_into(lo + 0.25 * (hi - lo), 2, a);
  spline.evaluate_into(lo + 0.75 * (hi - lo), 2, b);
  const double w = 0.5 * (hi - lo);
  return Vec3(b[6] - a[6], b[7] - a[7], b[8] - a[8]) / w;
}

// The path's derivatives by arc length s at u (σ = |C'| = ds/du, chain rule): p_s the
// unit tangent t, p_ss = κ n, p_sss = −κ² t + κ' n + κτ b (|p_sss|² = κ⁴ + κ'² + κ²τ²).
// Along the path at speed v = ṡ: p⃛ = p_sss ṡ³ + 3 p_ss ṡ s̈ + p_s s⃛.
struct ArcDerivatives {
  Vec3 p_s = Vec3::Zero(), p_ss = Vec3::Zero(), p_sss = Vec3::Zero();
};

ArcDerivatives arc_derivatives(const BSpline& spline, double u) {
  double c[9];
  spline.evaluate_into(u, 2, c);
  const Vec3 d1(c[3], c[4], c[5]), d2(c[6], c[7], c[8]);
  const Vec3 d3 = third_derivative(spline, u);
  ArcDerivatives out;
  const double sg = d1.norm();
  if (!(sg > 1e-12)) return out;
  const double sg_u = d1.dot(d2) / sg;
  const double sg_uu = (d2.squaredNorm() + d1.dot(d3)) / sg - sg_u * sg_u / sg;
  const double us = 1.0 / sg, uss = -sg_u / (sg * sg * sg);
  const double usss = (3.0 * sg_u * sg_u - sg_uu * sg) / (sg * sg * sg * sg * sg);
  out.p_s = d1 * us;
  out.p_ss = d2 * (us * us) + d1 * uss;
  out.p_sss = d3 * (us * us * us) + d2 * (3.0 * us * uss) + d1 * usss;
  return out;
}

// The jerk limit's share for the speed alone (v³ |d³p/ds³| <= kJerkSpeedShare J): the
// rest is left for changes of speed (d³s/dt³ and 3κ v dv/dt) within curves.
constexpr double kJerkSpeedShare = 0.8;

// The arc-length table of the path (u, s, κ; with a jerk limit J > 0 also du/ds and the
// speed cap of v³ |d³p/ds³| <= kJerkSpeedShare J at every entry and its neighbours).
Profile path_table(const SmoothPath& path, double V, double rate, double J) {
  const double U = path.u_max();
  const double step = std::min(kMaxTableStep, 0.25 * V / rate);
  const double count = std::ceil(U / step);
  if (count > 4.0 * kMaxSamples) throw ProcessingError("timing: the path is too long for the controller rate");
  Profile pr;
  const std::size_t M = pr.M = std::max<std::size_t>(2, static_cast<std::size_t>(count));
  auto& uu = pr.uu;
  auto& ss = pr.ss;
  auto& kk = pr.kk;
  uu.resize(M + 1);
  ss.resize(M + 1);
  kk.resize(M + 1);

  // Table of u, s, κ.
  Vec3 prev = Vec3::Zero();
  double prev_sigma = 0.0;  // |C'| at the previous entry
  for (std::size_t j = 0; j <= M; ++j) {
    const double u = U * double(j) / double(M);
    double c[9];
    path.position.evaluate_into(u, 2, c);
    const Vec3 p(c[0], c[1], c[2]), d1(c[3], c[4], c[5]), d2(c[6], c[7], c[8]);
    uu[j] = u;
    const double d1n = d1.norm();
    if (J > 0.0) {
      // Arc length by Simpson's rule on |C'| (the chord's error, κ² ds³/24 a step, would
      // make u(s) inconsistent with du/ds).
      pr.du_ds.push_back(d1n > 1e-12 ? 1.0 / d1n : 0.0);
      if (j > 0) {
        double m[6];
        path.position.evaluate_into(0.5 * (uu[j - 1] + u), 1, m);
        const double sm = Vec3(m[3], m[4], m[5]).norm();
        const double du = u - uu[j - 1];
        ss[j] = ss[j - 1] + du / 6.0 * (prev_sigma + 4.0 * sm + d1n);
      } else {
        ss[j] = 0.0;
      }
    } else {
      ss[j] = j == 0 ? 0.0 : ss[j - 1] + (p - prev).norm();
    }
    prev = p;
    prev_sigma = d1n;
    const double kappa = d1n > 1e-12 ? d1.cross(d2).norm() / (d1n * d1n * d1n) : 0.0;
    kk[j] = kappa;
  }
  if (J > 0.0) {
    std::vector<double> m(M + 1);
    for (std::size_t j = 0; j <= M; ++j) m[j] = arc_derivatives(path.position, uu[j]).p_sss.norm();
    pr.v_jerk.assign(M + 1, V);
    for (std::size_t j = 0; j <= M; ++j) {
      const double worst = std::max({m[j], m[j > 0 ? j - 1 : j], m[std::min(M, j + 1)]});
      if (worst > 0.0) pr.v_jerk[j] = std::min(V, std::cbrt(kJerkSpeedShare * J / worst));
    }
  }
  return pr;
}

// The speed profile on the table under V, A (and the table's jerk cap, if any); a_t (one
// per table step, or empty: none) bounds the tangential acceleration of each step.
void time_profile(Profile& pr, double V, double A, const std::vector<double>& a_t = {}) {
  const std::size_t M = pr.M;
  const auto& ss = pr.ss;
  const auto& kk = pr.kk;
  auto& vv = pr.vv;
  auto& tt = pr.tt;
  vv.resize(M + 1);
  for (std::size_t j = 0; j <= M; ++j) {
    const double kappa = kk[j];
    vv[j] = kappa > 0.0 ? std::min(V, std::sqrt(A / kappa)) : V;
    if (!pr.v_jerk.empty()) vv[j] = std::min(vv[j], pr.v_jerk[j]);
  }

  const double none = std::numeric_limits<double>::infinity();
  auto at_of = [&](std::size_t step) { return a_t.empty() ? none : a_t[step]; };
  // Forward and backward passes, starting and ending at rest, with constant tangential
  // acceleration within a table step: v² grows (forward) or falls (backward) by the most
  // that keeps |p̈|² = a_t² + (v²κ)² <= A² at both ends of the step.
  vv[0] = 0.0;
  vv[M] = 0.0;
  for (std::size_t j = 1; j <= M; ++j)
    vv[j] = std::sqrt(
        std::min(vv[j] * vv[j], next_v2(vv[j - 1] * vv[j - 1], kk[j - 1], kk[j], ss[j] - ss[j - 1], A, at_of(j - 1))));
  for (std::size_t j = M; j-- > 0;)
    vv[j] = std::sqrt(
        std::min(vv[j] * vv[j], next_v2(vv[j + 1] * vv[j + 1], kk[j + 1], kk[j], ss[j + 1] - ss[j], A, at_of(j))));
  tt.assign(M + 1, 0.0);
  for (std::size_t j = 1; j <= M; ++j) {
    const double ds = ss[j] - ss[j - 1];
    const double vs = vv[j] + vv[j - 1];
    // Never 0 for a step with length: speeds that underflow to 0 (an acceleration of
    // 1e-300 m/s²) take forever, and the sample count below refuses that.
    tt[j] = tt[j - 1] + (ds > 0.0 ? (vs > 0.0 ? 2.0 * ds / vs : std::numeric_limits<double>::infinity()) : 0.0);
  }
}

// The jerk-limited motion: the profile's s(t) averaged over a window of τ = 2A/J,
// s_J(t) = (1/τ) ∫_{t−τ}^{t} s(t') dt' (at rest before 0, at the end after T). Its speed,
// acceleration and jerk are (s(t) − s(t−τ))/τ, (v(t) − v(t−τ))/τ, (a(t) − a(t−τ))/τ: the
// speed and the tangential acceleration stay within the profile's bounds, the jerk within
// 2A/τ = J, and it starts and ends at rest with no acceleration; it takes τ longer.
struct Averaged {
  const Profile& pr;
  double tau;
  std::vector<double> cum;  // ∫_0^{tt[j]} s dt at the entries

  Averaged(const Profile& p, double window) : pr(p), tau(window), cum(p.M + 1, 0.0) {
    for (std::size_t j = 0; j < pr.M; ++j) {
      const double h = pr.tt[j + 1] - pr.tt[j];
      cum[j + 1] = cum[j] + pr.ss[j] * h + 0.5 * pr.vv[j] * h * h + pr.accel(j) * h * h * h / 6.0;
    }
  }
  double integral(double t) const {  // ∫_0^t s dt'
    if (t <= 0.0) return 0.0;
    if (t >= pr.T()) return cum[pr.M] + pr.ss[pr.M] * (t - pr.T());
    const std::size_t j = pr.step_at(t);
    const double h = std::clamp(t - pr.tt[j], 0.0, pr.tt[j + 1] - pr.tt[j]);
    return cum[j] + pr.ss[j] * h + 0.5 * pr.vv[j] * h * h + pr.accel(j) * h * h * h / 6.0;
  }
  double T() const { return pr.T() + tau; }
  void at(double t, double& s, double& v, double& a) const {
    s = std::clamp((integral(t) - integral(t - tau)) / tau, 0.0, pr.ss[pr.M]);
    double s1, v1, s0, v0;
    pr.at(t, s1, v1);
    pr.at(t - tau, s0, v0);
    v = std::max(0.0, (s1 - s0) / tau);
    a = (v1 - v0) / tau;
  }
};

// The jerk-limited motion is checked on a time grid this much finer than the rate: |p̈|
// against A and |p⃛| against J. Rounds of re-timing at most.
constexpr int kJerkCheckSubsteps = 4;
constexpr int kJerkRounds = 32;
// A check within this fraction of its bound passes (rounding of the differences that make
// the averaged motion); after the last round, within kJerkAccept.
constexpr double kJerkExact = 1e-9;
constexpr double kJerkAccept = 1e-3;

// The jerk-limited timing (see the header): the averaged profile, re-timed where the check
// finds |p̈| > A (the profile's acceleration bound lowered everywhere, as the window is a
// time) or |p⃛| > J (the tangential acceleration bound lowered on the table steps whose
// motion the averaged motion averages there, by the share of the jerk they caused).
TimedTrajectory time_jerk_limited(const SmoothPath& path, const TimingOptions& options, TimedTrajectory out) {
  const double U = path.u_max();
  const double V = options.speed, A = options.accel, J = options.jerk;
  double A_base = A;
  std::vector<double> a_t;  // per table step tangential bound, m/s²; empty: none yet
  Profile pr = path_table(path, V, options.rate, J);
  for (int round = 0;; ++round) {
    time_profile(pr, V, A_base, a_t);
    const double tau = 2.0 * A_base / J;
    const Averaged av(pr, tau);
    const double T = av.T();
    if (T * options.rate > kMaxSamples) throw ProcessingError("timing: more than 10^7 samples");
    double worst_a = 0.0, worst_j = 0.0, worst_j_s = 0.0, worst_j_t = 0.0;
    std::vector<double> lowered(pr.M, std::numeric_limits<double>::infinity());
    const double h = 1.0 / (options.rate * kJerkCheckSubsteps);
    const std::size_t checks = static_cast<std::size_t>(std::ceil(T / h));
    for (std::size_t k = 0; k <= checks; ++k) {
      const double t = std::min(T, double(k) * h);
      double s, v, a;
      av.at(t, s, v, a);
      worst_a = std::max(worst_a, std::hypot(a, v * v * pr.kappa_at(s)) / A);
      const double jt = (pr.accel_at(t) - pr.accel_at(t - tau)) / tau;
      const ArcDerivatives d = arc_derivatives(path.position, pr.u_at(s));
      const double speed_part = d.p_sss.norm() * v * v * v;
      const double jerk = (d.p_sss * (v * v * v) + d.p_ss * (3.0 * v * a) + d.p_s * jt).norm();
      if (jerk > worst_j * J) {
        worst_j = jerk / J;
        worst_j_s = s;
        worst_j_t = t;
      }
      if (jerk <= J * (1.0 + kJerkExact)) continue;
      // The steps the base profile runs through in [t − τ, t]: their accelerations make a
      // and d³s/dt³ here; scaled by f, so is the part of the jerk that is not the speed's.
      const double f = speed_part < J ? std::clamp((J - speed_part) / (jerk - speed_part), 0.125, 0.98) : 0.5;
      const std::size_t j0 = t - tau <= 0.0 ? 0 : pr.step_at(t - tau), j1 = t >= pr.T() ? pr.M - 1 : pr.step_at(t);
      double a_w = 0.0;
      for (std::size_t j = j0; j <= j1; ++j) a_w = std::max(a_w, std::abs(pr.accel(j)));
      for (std::size_t j = j0; j <= j1; ++j) lowered[j] = std::min(lowered[j], 0.98 * f * a_w);
    }
    const bool accel_over = worst_a > 1.0 + kJerkExact, jerk_over = worst_j > 1.0 + kJerkExact;
    if ((accel_over || jerk_over) && round + 1 < kJerkRounds) {
      if (accel_over) A_base /= worst_a * 1.001;
      if (jerk_over) {
        if (a_t.empty()) a_t.assign(pr.M, std::numeric_limits<double>::infinity());
        for (std::size_t j = 0; j < pr.M; ++j) a_t[j] = std::min(a_t[j], lowered[j]);
      }
      continue;
    }
    if (worst_a > 1.0 + kJerkAccept)
      throw ProcessingError("timing: the jerk limit and the acceleration bound cannot both be met on this path");
    if (worst_j > 1.0 + kJerkAccept)
      throw ProcessingError("timing: the jerk limit " + shown(J) + " m/s^3 cannot be met at s = " + shown(worst_j_s) +
                            " m (t = " + shown(worst_j_t) + " s): the tool's jerk is " + shown(worst_j * J) +
                            " m/s^3 there after " + std::to_string(kJerkRounds) + " rounds of re-timing");
    out.length = pr.ss[pr.M];
    const std::size_t K = static_cast<std::size_t>(std::floor(T * options.rate));
    out.samples.reserve(K + 2);
    for (std::size_t k = 0; k <= K; ++k) {
      const double t = double(k) / options.rate;
      if (t > T) break;
      double s, v, a;
      av.at(t, s, v, a);
      out.samples.push_back(sample_at(path, pr.u_at(s), s, t, v));
    }
    if (T - out.samples.back().t > 1e-9) {
      out.samples.push_back(sample_at(path, U, pr.ss[pr.M], T, 0.0));
    } else {
      out.samples.back() = sample_at(path, U, pr.ss[pr.M], out.samples.back().t, 0.0);
    }
    return out;
  }
}

}  // namespace

TimedTrajectory time_path(const SmoothPath& path, const TimingOptions& options) {
  check_positive(options.speed, "speed");
  check_positive(options.accel, "acceleration");
  check_positive(options.rate, "rate");
  if (options.rate > kMaxRate) throw InputError("rate " + shown(options.rate) + " Hz: above " + shown(kMaxRate) + " Hz");
  if (!std::isfinite(options.jerk) || options.jerk < 0.0) throw InputError("jerk must be finite and >= 0 (0: none)");
  TimedTrajectory out;
  out.timing = options;
  out.tolerance = path.tolerance;
  out.max_deviation = path.max_deviation;
  out.max_approach_deviation = path.max_approach_deviation;
  if (path.single || path.u_max() <= 0.0) {
    out.samples.push_back(sample_at(path, 0.0, 0.0, 0.0, 0.0));
    return out;
  }
  if (options.jerk > 0.0) return time_jerk_limited(path, options, std::move(out));
  const double U = path.u_max();
  const double V = options.speed, A = options.accel;

  Profile pr = path_table(path, V, options.rate, 0.0);
  time_profile(pr, V, A);
  const std::size_t M = pr.M;
  const auto& uu = pr.uu;
  const auto& ss = pr.ss;
  const auto& vv = pr.vv;
  const auto& tt = pr.tt;
  const double T = tt[M];
  out.length = ss[M];
  if (!(T * options.rate <= kMaxSamples))
    throw InputError("timing: at speed " + shown(V) + " m/s and acceleration " + shown(A) + " m/s^2 the " +
                     shown(ss[M]) + " m path takes " + shown(T) + " s: more than " + shown(kMaxSamples) +
                     " samples at " + shown(options.rate) + " Hz");

  const std::size_t K = static_cast<std::size_t>(std::floor(T * options.rate));
  out.samples.reserve(K + 2);
  std::size_t j = 0;
  for (std::size_t k = 0; k <= K; ++k) {
    const double t = double(k) / options.rate;
    if (t > T) break;
    while (j + 1 < M && tt[j + 1] <= t) ++j;
    const double ds = ss[j + 1] - ss[j];
    const double acc = ds > 0.0 ? (vv[j + 1] * vv[j + 1] - vv[j] * vv[j]) / (2.0 * ds) : 0.0;
    const double tau = std::clamp(t - tt[j], 0.0, tt[j + 1] - tt[j]);
    const double s = std::min(ss[j + 1], ss[j] + vv[j] * tau + 0.5 * acc * tau * tau);
    const double v = std::max(0.0, vv[j] + acc * tau);
    const double f = ds > 0.0 ? std::clamp((s - ss[j]) / ds, 0.0, 1.0) : 0.0;
    out.samples.push_back(sample_at(path, uu[j] + f * (uu[j + 1] - uu[j]), s, t, v));
  }
  // The end, at rest. 1 ns: closer than that the last grid sample is the end.
  if (T - out.samples.back().t > 1e-9) {
    out.samples.push_back(sample_at(path, U, ss[M], T, 0.0));
  } else {
    out.samples.back() = sample_at(path, U, ss[M], out.samples.back().t, 0.0);
  }
  return out;
}

TimedTrajectory time_scale(const TimedTrajectory& timed, double k) {
  if (!(k > 0.0 && k <= 1.0)) throw InputError("time scale factor must be in (0, 1]");
  if (timed.samples.empty()) throw InputError("timed trajectory has no samples");
  TimedTrajectory out = timed;
  out.timing.speed *= k;
  out.timing.accel *= k * k;
  out.timing.jerk *= k * k * k;
  if (k == 1.0 || timed.samples.size() == 1) return out;
  out.samples.clear();
  const auto& in = timed.samples;
  const double T = in.back().t / k;
  const double rate = timed.timing.rate;
  if (!(rate > 0.0 && rate <= kMaxRate)) throw InputError("rate " + shown(rate) + " Hz: not in (0, " + shown(kMaxRate) + "]");
  if (!(T * rate <= kMaxSamples))
    throw InputError("time scale " + shown(k) + ": " + shown(T) + " s at " + shown(rate) + " Hz is more than " +
                     shown(kMaxSamples) + " samples");
  const std::size_t K = static_cast<std::size_t>(std::floor(T * rate));
  // Orientation as sign-aligned quaternion components with Catmull-Rom tangents: C¹, so
  // the angular velocity does not jump at the old samples (a piecewise slerp would, and
  // the joints' accelerations would then not fall as k²).
  std::vector<Eigen::Vector4d> Q(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Quaterniond q = frame_quaternion(in[i].n, in[i].o, in[i].a);
    Q[i] = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    if (i > 0 && Q[i].dot(Q[i - 1]) < 0.0) Q[i] = -Q[i];
  }
  std::vector<Eigen::Vector4d> dQ(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::size_t lo = i == 0 ? 0 : i - 1, hi = std::min(i + 1, in.size() - 1);
    dQ[i] = (Q[hi] - Q[lo]) / (in[hi].t - in[lo].t);
  }
  std::size_t j = 0;
  auto at = [&](double t_new) {
    const double t = std::min(t_new * k, in.back().t);
    while (j + 2 < in.size() && in[j + 1].t <= t) ++j;
    const TimedSample& a = in[j];
    const TimedSample& b = in[j + 1];
    const double h = b.t - a.t;
    const double x = h > 0.0 ? std::clamp((t - a.t) / h, 0.0, 1.0) : 0.0;
    const double h00 = 2 * x * x * x - 3 * x * x + 1, h10 = x * x * x - 2 * x * x + x;
    const double h01 = -2 * x * x * x + 3 * x * x, h11 = x * x * x - x * x;
    TimedSample s;
    s.t = t_new;
    s.p = h00 * a.p + h10 * h * a.v + h01 * b.p + h11 * h * b.v;
    s.s = a.s + x * (b.s - a.s);
    s.speed = k * (a.speed + x * (b.speed - a.speed));
    s.phase = a.phase;
    const Vec3 va = a.v, vb = b.v;
    s.v = k * (va + x * (vb - va));
    const Eigen::Vector4d qv = h00 * Q[j] + h10 * h * dQ[j] + h01 * Q[j + 1] + h11 * h * dQ[j + 1];
    const Mat3 R = Eigen::Quaterniond(qv[0], qv[1], qv[2], qv[3]).normalized().toRotationMatrix();
    s.n = R.col(0);
    s.o = R.col(1);
    s.a = R.col(2);
    return s;
  };
  for (std::size_t i = 0; i <= K; ++i) out.samples.push_back(at(double(i) / rate));
  if (T - out.samples.back().t > 1e-9) out.samples.push_back(at(T));
  out.samples.back().speed = 0.0;
  out.samples.back().v = Vec3::Zero();
  return out;
}

}  // namespace aimpath::motion
