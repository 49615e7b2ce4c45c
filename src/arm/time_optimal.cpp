#include "aimpath/arm/time_optimal.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::arm {
namespace {

constexpr double kMaxSamples = 1e7;
constexpr double kMaxStations = 1e6;
// Arc-length table: steps of at most 1 mm (as motion::time_path), finer in tight curves.
constexpr double kTableStep = 1e-3;
constexpr double kTableTurn = 0.02;
constexpr std::size_t kMaxTable = 100'000'000;
// IK offset for q' and q'' by central differences: IK converges to ~1e-10 rad, so
// q'' is good to ~1e-4 rad/m², while the truncation error δ²·q''''/12 stays far below
// the limits' scale.
constexpr double kDiffStep = 1e-3;
// Edges of the polygon inscribed in the tool-acceleration disk (upper half, κx >= 0): its
// vertices lie on the circle at kπ/m, so a pure tangential or pure centripetal
// acceleration gets the full bound and no direction loses more than 1 − cos(π/2m) ≈ 0.9 %.
constexpr int kPolygonEdges = 12;
// Refinement: a stage is split at its midpoint where a joint limit at one of its probes
// is exceeded by more than this fraction, for at most kMaxRefinements rounds and
// kMaxRefinedStations times the stations asked for.
constexpr double kRefineSlack = 0.01;
constexpr int kProbes = 3;  // odd: the middle one is the midpoint
constexpr int kMaxRefinements = 12;
constexpr std::size_t kMaxRefinedStations = 8;
// The jerk of the samples (third differences at the rate) passes within this fraction of
// the limit, as motion::time_path's samples do.
constexpr double kJerkSlack = 0.02;
// A station runs "at speed" within this fraction of the requested speed.
constexpr double kAtSpeed = 1e-3;

void check_positive(double v, const char* what) {
  if (!std::isfinite(v) || v <= 0.0)
    throw InputError(std::string("time-optimal timing: ") + what + " must be finite and > 0, got " + std::to_string(v));
}

// a·u + b·x <= c, scaled so that c = 1 where c > 0; tag says which limit it is.
struct Line {
  double a = 0.0, b = 0.0, c = 0.0;
  int tag = -1;  // index into the limit table; -1 for the pass's own lines (x >= 0, the sets)
};

// The limits, tagged: 0 = tool speed, 1 = tool acceleration, 2 + 2j = joint j velocity,
// 3 + 2j = joint j acceleration.
TimingLimit limit_of(int tag, const ArmModel& model) {
  TimingLimit l;
  if (tag <= 0) return l;
  if (tag == 1) {
    l.kind = TimingLimit::Kind::kToolAccel;
    return l;
  }
  l.joint = (tag - 2) / 2;
  l.kind = (tag - 2) % 2 == 0 ? TimingLimit::Kind::kJointVelocity : TimingLimit::Kind::kJointAccel;
  l.joint_name = model.joints[static_cast<std::size_t>(l.joint)].name;
  return l;
}

Line normalised(double a, double b, double c, int tag) {
  return c > 0.0 ? Line{a / c, b / c, 1.0, tag} : Line{a, b, c, tag};
}

// max x over {(u, x): every line holds}, exactly: the optimum of a bounded two-variable
// LP is a vertex, where a line bounding u from above (a > 0) meets one bounding it from
// below (a < 0), or a line bounding x alone (a = 0). The candidates are tried from the
// largest x down; the first at which the u-interval is not empty is the answer. 0 when
// none is (cannot happen for these limits, which all hold at u = x = 0, short of rounding).
double max_x(const std::vector<Line>& lines, std::vector<double>& candidates) {
  double x_hi = std::numeric_limits<double>::infinity();
  for (const Line& l : lines)
    if (l.a == 0.0 && l.b > 0.0) x_hi = std::min(x_hi, l.c / l.b);
  candidates.clear();
  if (std::isfinite(x_hi)) candidates.push_back(x_hi);
  for (const Line& p : lines) {
    if (!(p.a > 0.0)) continue;
    for (const Line& q : lines) {
      if (!(q.a < 0.0)) continue;
      // (c_p − b_p x)/a_p = (c_q − b_q x)/a_q
      const double den = p.b * q.a - q.b * p.a;
      if (den == 0.0) continue;
      const double x = (p.c * q.a - q.c * p.a) / den;
      if (x >= 0.0 && x < x_hi) candidates.push_back(x);
    }
  }
  std::sort(candidates.begin(), candidates.end(), std::greater<>());
  for (const double x : candidates) {
    double u_lo = -std::numeric_limits<double>::infinity(), u_hi = std::numeric_limits<double>::infinity();
    bool ok = true;
    for (const Line& l : lines) {
      const double r = l.c - l.b * x;  // a·u <= r
      if (l.a > 0.0) u_hi = std::min(u_hi, r / l.a);
      else if (l.a < 0.0) u_lo = std::max(u_lo, r / l.a);
      else ok = ok && r >= -1e-12 * (std::abs(l.c) + std::abs(l.b * x));
    }
    if (ok && u_lo <= u_hi + 1e-9 * (std::abs(u_hi) + std::abs(u_lo)) + 1e-15) return x;
  }
  return 0.0;
}

// The largest u with every line holding at this x (lines with a == 0 do not bound u).
double max_u(const std::vector<Line>& lines, double x) {
  double hi = std::numeric_limits<double>::infinity();
  for (const Line& l : lines)
    if (l.a > 0.0) hi = std::min(hi, (l.c - l.b * x) / l.a);
  return hi;
}

struct Table {
  std::vector<double> u, s, kappa, speed;  // spline parameter, arc length, curvature, |C'(u)|
  // u at arc length s: cubic Hermite between the entries with du/ds = 1/|C'(u)| at them, so
  // that u(s) has no kinks (a kink in u(s) is a jump in the tool's velocity; at the end of
  // a path, where the joints turn fast per metre, a visible jump in theirs).
  double at(double s_query) const {
    const auto it = std::upper_bound(s.begin(), s.end(), s_query);
    if (it == s.begin()) return u.front();
    if (it == s.end()) return u.back();
    const std::size_t j = static_cast<std::size_t>(it - s.begin());
    const double h = s[j] - s[j - 1];
    if (!(h > 0.0)) return u[j - 1];
    const double f = (s_query - s[j - 1]) / h;
    const double m0 = speed[j - 1] > 0.0 ? h / speed[j - 1] : u[j] - u[j - 1];
    const double m1 = speed[j] > 0.0 ? h / speed[j] : u[j] - u[j - 1];
    const double f2 = f * f, f3 = f2 * f;
    return (2 * f3 - 3 * f2 + 1) * u[j - 1] + (f3 - 2 * f2 + f) * m0 + (-2 * f3 + 3 * f2) * u[j] + (f3 - f2) * m1;
  }
};

// Steps of at most kTableStep, and of at most kTableTurn radians of the tangent's turn,
// so that a smoothed corner's curvature peak (a radius of a few mm) is sampled closely and
// its chords are its arc (relative error turn²/24 ≈ 2e-5).
Table arc_length_table(const motion::SmoothPath& path) {
  const double U = path.u_max();
  Table t;
  double u = 0.0;
  Vec3 prev = Vec3::Zero();
  for (;;) {
    double c[9];
    path.position.evaluate_into(u, 2, c);
    const Vec3 p(c[0], c[1], c[2]), d1(c[3], c[4], c[5]), d2(c[6], c[7], c[8]);
    const double n1 = d1.norm();
    const double kappa = n1 > 1e-12 ? d1.cross(d2).norm() / (n1 * n1 * n1) : 0.0;
    t.s.push_back(t.u.empty() ? 0.0 : t.s.back() + (p - prev).norm());
    t.u.push_back(u);
    t.speed.push_back(n1);
    t.kappa.push_back(kappa);
    prev = p;
    if (u >= U) break;
    if (t.u.size() > kMaxTable) throw ProcessingError("time-optimal timing: the path is too long or too tightly curved");
    const double ds = std::min(kTableStep, kappa > 0.0 ? kTableTurn / kappa : kTableStep);
    // du from ds by |C'|; never below a millionth of a table step (a cusp, C' = 0).
    u = std::min(U, u + std::max(ds / std::max(n1, 1e-12), 1e-6 * kTableStep));
  }
  return t;
}

// A station of the grid: where it is, the joints there and their path derivatives
// q' = dq/ds, q'' = d²q/ds² (IK at s and s ± δ, seeded by the station's solution).
struct Station {
  double s = 0.0, u = 0.0;  // arc length, spline parameter
  Eigen::VectorXd q, d1, d2;
  bool solved = false;
};

void derive_station(Station& st, const motion::SmoothPath& path, const Table& table, const ArmModel& model,
                    const Iso3& X_VB, const IkOptions& ik, double length) {
  st.solved = false;
  // Central where the path allows, one-sided at its ends.
  const double d = std::min(kDiffStep, 0.5 * length);
  int k0 = -1;
  if (st.s - d < 0.0) k0 = 0;
  if (st.s + d > length) k0 = -2;
  std::array<Eigen::VectorXd, 3> q;
  for (int k = 0; k < 3; ++k) {
    const int offset = k0 + k;
    if (offset == 0) {
      q[k] = st.q;
      continue;
    }
    const motion::PathPose pose = path.evaluate(table.at(st.s + offset * d));
    const IkSolution sol = solve_ik(model, X_VB, IkTarget{pose.p, pose.a, pose.n}, st.q, ik);
    if (sol.status != IkStatus::kSolved) return;
    q[k] = sol.q;
  }
  st.d2 = (q[0] - 2.0 * q[1] + q[2]) / (d * d);
  if (k0 == -1) st.d1 = (q[2] - q[0]) / (2.0 * d);
  if (k0 == 0) st.d1 = (-3.0 * q[0] + 4.0 * q[1] - q[2]) / (2.0 * d);
  if (k0 == -2) st.d1 = (q[0] - 4.0 * q[1] + 3.0 * q[2]) / (2.0 * d);
  st.solved = true;
}

// A new station at s, its IK seeded by a neighbour's joints.
Station make_station(double s, const Eigen::VectorXd& seed, const motion::SmoothPath& path, const Table& table,
                     const ArmModel& model, const Iso3& X_VB, const IkOptions& ik, double length) {
  Station st;
  st.s = s;
  st.u = table.at(s);
  const motion::PathPose pose = path.evaluate(st.u);
  const IkSolution sol = solve_ik(model, X_VB, IkTarget{pose.p, pose.a, pose.n}, seed, ik);
  st.q = sol.q;
  if (sol.status == IkStatus::kSolved) derive_station(st, path, table, model, X_VB, ik, length);
  return st;
}

// The joint limits at one station as lines in (u, x), after the tool speed.
void station_lines(const Station& st, const ArmModel& model, double V2, double scale, std::vector<Line>& ls) {
  ls.clear();
  ls.push_back(normalised(0.0, 1.0, V2, 0));
  if (!st.solved) return;
  for (std::size_t j = 0; j < model.dof(); ++j) {
    const ArmJoint& J = model.joints[j];
    const int tag = 2 + 2 * static_cast<int>(j);
    const double d1 = st.d1[static_cast<Eigen::Index>(j)], d2 = st.d2[static_cast<Eigen::Index>(j)];
    const double v = scale * J.velocity, a = scale * J.acceleration;
    if (std::abs(d1) > 0.0) ls.push_back(normalised(0.0, d1 * d1, v * v, tag));
    ls.push_back(normalised(d1, d2, a, tag + 1));
    ls.push_back(normalised(-d1, -d2, a, tag + 1));
  }
}

// |(u, κx)| <= A by the inscribed polygon: edge normals at (k + ½)π/m, distance A cos(π/2m).
void tool_accel_lines(double kappa, double A, double shift, std::vector<Line>& ls) {
  for (int k = 0; k < kPolygonEdges; ++k) {
    const double th = (k + 0.5) * M_PI / kPolygonEdges;
    const double a = std::cos(th), b = std::sin(th) * kappa;
    ls.push_back(normalised(a + shift * b, b, A * std::cos(0.5 * M_PI / kPolygonEdges), 1));
  }
}

// TOPP-RA on the stations' lines: x_i = ṡ² at the stations, u_i = s̈ on [s_i, s_{i+1}].
// Stage i holds the limits of both its stations (TOPP-RA's first-order interpolation):
// those of s_{i+1} at x_{i+1} = x_i + 2Δu_i, so the last station's limits hold too. The
// tool's acceleration is bounded at both ends with the stage's largest curvature kappa[i];
// |(u, κx)| is convex in x, which is linear along the stage, so it holds all along.
void topp_passes(const std::vector<double>& s, const std::vector<std::vector<Line>>& lines,
                 const std::vector<double>& kappa, double A, std::vector<std::vector<Line>>& stage,
                 std::vector<double>& x, std::vector<double>& uu) {
  const std::size_t N = s.size() - 1;
  stage.resize(N);
  for (std::size_t i = 0; i < N; ++i) {
    const double D = s[i + 1] - s[i];
    stage[i] = lines[i];
    for (const Line& l : lines[i + 1]) stage[i].push_back(Line{l.a + 2.0 * D * l.b, l.b, l.c, l.tag});
    tool_accel_lines(kappa[i], A, 0.0, stage[i]);
    tool_accel_lines(kappa[i], A, 2.0 * D, stage[i]);
  }
  // Backward: controllable sets [0, xbar_i], xbar_N = 0 (at rest at the end).
  std::vector<double> xbar(N + 1, 0.0);
  std::vector<Line> work;
  std::vector<double> candidates;
  for (std::size_t i = N; i-- > 0;) {
    const double D = s[i + 1] - s[i];
    work = stage[i];
    work.push_back(Line{0.0, -1.0, 0.0, -1});                   // x >= 0
    work.push_back(normalised(2.0 * D, 1.0, xbar[i + 1], -1));  // x + 2Δu <= xbar_{i+1}
    work.push_back(Line{-2.0 * D, -1.0, 0.0, -1});              // x + 2Δu >= 0
    xbar[i] = max_x(work, candidates);
  }
  // Forward, greedy: from rest, the largest u that keeps x_{i+1} controllable.
  x.assign(N + 1, 0.0);
  uu.assign(N, 0.0);
  for (std::size_t i = 0; i < N; ++i) {
    const double D = s[i + 1] - s[i];
    const double u_hi = std::min(max_u(stage[i], x[i]), (xbar[i + 1] - x[i]) / (2.0 * D));
    x[i + 1] = std::clamp(x[i] + 2.0 * D * u_hi, 0.0, xbar[i + 1]);
    uu[i] = (x[i + 1] - x[i]) / (2.0 * D);
  }
}

template <class... Args>
std::string fmt(const char* format, Args... args) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, args...);
  return buf;
}

}  // namespace

std::string TimingLimit::describe() const {
  switch (kind) {
    case Kind::kToolSpeed: return "tool speed";
    case Kind::kToolAccel: return "tool acceleration";
    case Kind::kJointVelocity: return "joint '" + joint_name + "' velocity";
    case Kind::kJointAccel: return "joint '" + joint_name + "' acceleration";
  }
  return "";
}

std::string TimeOptimalReport::summary() const {
  std::string out;
  for (const SlowStretch& st : slow) {
    out += fmt("%.3f-%.3f m", st.s_begin, st.s_end) + fmt(" (%.2f-%.2f s)", st.t_begin, st.t_end) +
           fmt(": min %.1f mm/s", st.min_speed * 1e3) + ", " + st.limit.describe() + "\n";
  }
  return out;
}

TimeOptimalResult time_optimal(const motion::SmoothPath& path, const ArmModel& model, const Iso3& X_VB,
                               const TimeOptimalOptions& options) {
  check_positive(options.speed, "speed");
  check_positive(options.accel, "acceleration");
  check_positive(options.rate, "rate");
  check_positive(options.step, "step");
  if (!(options.joint_margin >= 0.0 && options.joint_margin < 1.0))
    throw InputError("time-optimal timing: joint margin must be in [0, 1), got " + std::to_string(options.joint_margin));
  if (!std::isfinite(options.jerk) || options.jerk < 0.0)
    throw InputError("time-optimal timing: jerk must be finite and >= 0 (0: none), got " + std::to_string(options.jerk));
  if (!path.single && path.position.knots.empty()) throw InputError("time-optimal timing: the path is empty");

  TimeOptimalResult result;
  motion::TimedTrajectory& out = result.timed;
  out.timing.speed = options.speed;
  out.timing.accel = options.accel;
  out.timing.rate = options.rate;
  out.tolerance = path.tolerance;
  out.max_deviation = path.max_deviation;
  out.max_approach_deviation = path.max_approach_deviation;
  TimeOptimalReport& report = result.report;
  report.speed = options.speed;
  if (path.single || path.u_max() <= 0.0) {
    out.samples.push_back(motion::sample_at(path, 0.0, 0.0, 0.0, 0.0));
    result.joints = solve_joint_trajectory(model, X_VB, out, options.solve);
    report.station_s = {0.0};
    report.station_speed = {0.0};
    report.at_speed_fraction = 1.0;
    return result;
  }

  // Stations at equal arc length.
  const Table table = arc_length_table(path);
  const double L = table.s.back();
  const double count = std::ceil(L / options.step - 1e-9);
  if (count > kMaxStations) throw ProcessingError("time-optimal timing: more than 10^6 stations");
  // Two stages at least: from rest to rest needs a station in between.
  const std::size_t N0 = std::max<std::size_t>(2, static_cast<std::size_t>(count));
  std::vector<Station> st(N0 + 1);
  for (std::size_t i = 0; i <= N0; ++i) {
    st[i].s = i == N0 ? L : L * double(i) / double(N0);
    st[i].u = table.at(st[i].s);
  }
  // The joints at the stations: one branch, chosen as solve_joint_trajectory chooses it
  // (the stations stand in for samples, at the requested speed).
  {
    motion::TimedTrajectory as_samples;
    as_samples.timing.speed = options.speed;
    as_samples.timing.rate = options.rate;
    for (const Station& p : st)
      as_samples.samples.push_back(motion::sample_at(path, p.u, p.s, p.s / options.speed, options.speed));
    const JointTrajectory jt = solve_joint_trajectory(model, X_VB, as_samples, options.solve);
    for (std::size_t i = 0; i <= N0; ++i) {
      st[i].q = jt.samples[i].q;
      if (jt.samples[i].status == IkStatus::kSolved)
        derive_station(st[i], path, table, model, X_VB, options.solve.ik, L);
    }
  }

  // TOPP-RA, then a check of every interval at kProbes points inside (the limits hold at
  // the stations only): where a joint's velocity or acceleration at one of them exceeds
  // its limit by more than kRefineSlack, the midpoint becomes a station, and again, until
  // none does.
  const double V2 = options.speed * options.speed;
  const double A = options.accel;
  const double scale = 1.0 - options.joint_margin;
  std::vector<double> s, x, uu, kappa;
  std::vector<std::vector<Line>> lines, stage;
  using Probes = std::vector<Station>;
  std::vector<Probes> probes;  // per interval, its probes once computed
  for (int round = 0;; ++round) {
    const std::size_t N = st.size() - 1;
    s.resize(N + 1);
    for (std::size_t i = 0; i <= N; ++i) s[i] = st[i].s;
    lines.resize(N + 1);
    for (std::size_t i = 0; i <= N; ++i) station_lines(st[i], model, V2, scale, lines[i]);
    // The largest curvature on each stage: the table's entries in it and either side of it.
    kappa.assign(N, 0.0);
    for (std::size_t i = 0; i < N; ++i) {
      const auto b = table.s.begin();
      const std::size_t lo = static_cast<std::size_t>(std::upper_bound(b, table.s.end(), s[i]) - b);
      const std::size_t hi = static_cast<std::size_t>(std::lower_bound(b, table.s.end(), s[i + 1]) - b);
      for (std::size_t j = lo == 0 ? 0 : lo - 1; j <= std::min(hi, table.s.size() - 1); ++j)
        kappa[i] = std::max(kappa[i], table.kappa[j]);
    }
    topp_passes(s, lines, kappa, A, stage, x, uu);
    if (round == kMaxRefinements || st.size() > kMaxRefinedStations * (N0 + 1)) break;
    std::vector<Station> refined;
    std::vector<Probes> refined_probes;
    refined.reserve(st.size() * 2);
    refined_probes.reserve(st.size() * 2);
    probes.resize(N);
    bool split = false;
    for (std::size_t i = 0; i < N; ++i) {
      refined.push_back(st[i]);
      Probes& pr = probes[i];
      if (st[i].solved && pr.empty())
        for (int k = 1; k <= kProbes; ++k)
          pr.push_back(make_station(s[i] + (s[i + 1] - s[i]) * k / (kProbes + 1.0), st[i].q, path, table, model,
                                    X_VB, options.solve.ik, L));
      double worst = 0.0;
      for (const Station& m : pr) {
        if (!m.solved) continue;
        const double xm = x[i] + 2.0 * uu[i] * (m.s - s[i]), vm = std::sqrt(std::max(0.0, xm));
        for (std::size_t j = 0; j < model.dof(); ++j) {
          const auto jj = static_cast<Eigen::Index>(j);
          worst = std::max(worst, std::abs(m.d1[jj]) * vm / (scale * model.joints[j].velocity));
          worst = std::max(worst, std::abs(m.d1[jj] * uu[i] + m.d2[jj] * xm) / (scale * model.joints[j].acceleration));
        }
      }
      if (worst > 1.0 + kRefineSlack && !pr.empty()) {
        // The middle probe becomes a station; the outer ones are re-made with the halves.
        refined.push_back(std::move(pr[kProbes / 2]));
        refined_probes.emplace_back();
        refined_probes.emplace_back();
        split = true;
      } else {
        refined_probes.push_back(std::move(pr));
      }
    }
    refined.push_back(st[N]);
    if (!split) break;
    st = std::move(refined);
    probes = std::move(refined_probes);
  }
  const std::size_t N = st.size() - 1;
  for (const Station& p : st)
    if (!p.solved && report.unreachable_stations++ == 0) report.first_unreachable_s = p.s;

  // Time at the stations (constant u between them: ṡ linear in t).
  std::vector<double> t(N + 1, 0.0), v(N + 1);
  for (std::size_t i = 0; i <= N; ++i) v[i] = std::sqrt(std::max(0.0, x[i]));
  for (std::size_t i = 0; i < N; ++i) {
    const double vs = v[i] + v[i + 1];
    if (!(vs > 0.0)) throw ProcessingError("time-optimal timing: the limits leave the tool no motion at s = " +
                            std::to_string(s[i]) + " m");
    t[i + 1] = t[i] + 2.0 * (s[i + 1] - s[i]) / vs;
  }
  const double T = t[N];
  if (T * options.rate > kMaxSamples) throw ProcessingError("time-optimal timing: more than 10^7 samples");
  out.length = L;

  // The report: which limit is closest to active at each station (smallest slack at the
  // chosen u, x; the last station takes the one before), and the stretches below speed.
  report.duration = T;
  report.length = L;
  report.station_s = s;
  report.station_speed = v;
  std::vector<int> binding(N + 1, 0);
  const double v_slow = options.speed * (1.0 - kAtSpeed);
  for (std::size_t i = 0; i < N; ++i) {
    double least = std::numeric_limits<double>::infinity();
    for (const Line& l : stage[i]) {
      if (l.tag == 0 && v[i] < v_slow) continue;  // below speed, some other limit holds it
      const double slack = l.c - (l.a * uu[i] + l.b * x[i]);
      if (slack < least) {
        least = slack;
        binding[i] = l.tag;
      }
    }
  }
  binding[N] = binding[N - 1];
  double at_speed = 0.0;
  for (std::size_t i = 0; i < N; ++i)
    if (v[i] >= v_slow && v[i + 1] >= v_slow) at_speed += s[i + 1] - s[i];
  report.at_speed_fraction = L > 0.0 ? at_speed / L : 1.0;
  for (std::size_t i = 0; i <= N; ++i) {
    if (v[i] >= v_slow) continue;
    const TimingLimit lim = limit_of(binding[i], model);
    if (!report.slow.empty() && report.slow.back().limit == lim && i > 0 && v[i - 1] < v_slow &&
        report.slow.back().s_end == s[i - 1]) {
      SlowStretch& last = report.slow.back();
      last.s_end = s[i];
      last.t_end = t[i];
      last.min_speed = std::min(last.min_speed, v[i]);
      continue;
    }
    report.slow.push_back(SlowStretch{s[i], s[i], t[i], t[i], v[i], lim});
  }

  // Samples at the controller rate.
  const std::size_t K = static_cast<std::size_t>(std::floor(T * options.rate));
  out.samples.reserve(K + 2);
  std::size_t j = 0;
  for (std::size_t k = 0; k <= K; ++k) {
    const double tk = double(k) / options.rate;
    if (tk > T) break;
    while (j + 1 < N && t[j + 1] <= tk) ++j;
    const double tau = std::clamp(tk - t[j], 0.0, t[j + 1] - t[j]);
    const double sk = std::clamp(s[j] + v[j] * tau + 0.5 * uu[j] * tau * tau, s[j], s[j + 1]);
    const double vk = std::max(0.0, v[j] + uu[j] * tau);
    out.samples.push_back(motion::sample_at(path, table.at(sk), sk, tk, vk));
  }
  // The end, at rest. 1 ns: closer than that the last grid sample is the end.
  if (T - out.samples.back().t > 1e-9) {
    out.samples.push_back(motion::sample_at(path, path.u_max(), L, T, 0.0));
  } else {
    out.samples.back() = motion::sample_at(path, path.u_max(), L, out.samples.back().t, 0.0);
  }

  if (options.jerk > 0.0) {
    // s̈ steps at the stations: the jerk is checked on the samples, and refused where over.
    const double h = 1.0 / options.rate;
    const auto& x = out.samples;
    for (std::size_t i = 3; i + 1 < x.size(); ++i) {
      const double d3 = (x[i].p - 3.0 * x[i - 1].p + 3.0 * x[i - 2].p - x[i - 3].p).norm() / (h * h * h);
      if (d3 > options.jerk * (1.0 + kJerkSlack)) {
        char text[400];
        std::snprintf(text, sizeof text,
                      "time-optimal timing: the tool's jerk is %.3g m/s^3 at sample %zu (t = %.3f s, s = %.4f m), "
                      "above the jerk limit %.3g m/s^3: the joint-limited timing has no jerk limit (its s'' steps "
                      "at the stations); time the path without one",
                      d3, i - 1, x[i - 1].t, x[i - 1].s, options.jerk);
        throw ProcessingError(text);
      }
    }
  }
  out.timing.jerk = options.jerk;

  SolveOptions follow = options.solve;
  if (st[0].solved) follow.q_current = st[0].q;
  result.joints = solve_joint_trajectory(model, X_VB, out, follow);
  return result;
}

}  // namespace aimpath::arm
