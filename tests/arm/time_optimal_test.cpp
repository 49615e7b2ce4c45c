// Time-optimal timing against what it must do, checked independently of how it does it:
// the analytic trapezoid on a straight pass, every joint's velocity and acceleration by
// finite differences of IK on the output samples, the duration against a brute-force
// dynamic programme over (s, ṡ) written plainly here, the tool's acceleration vector in a
// corner, a local slow-down near the wrist singularity, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/time_optimal.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::arm {
namespace {

const ArmModel& arm() { return paper_arm(); }

// Points every cm along a polyline on the bottom (z = −1.45), tool pointing down.
path::Trajectory bottom_polyline(const std::vector<Vec3>& corners, double step = 0.01) {
  path::Trajectory t;
  for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
    const Vec3 d = corners[c + 1] - corners[c];
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / step)));
    for (int i = c == 0 ? 0 : 1; i <= n; ++i) {
      path::TrajectoryPoint p;
      p.p = corners[c] + d * (double(i) / n);
      p.a = Vec3(0, 0, -1);
      t.points.push_back(p);
    }
  }
  path::complete_frames(t);
  return t;
}

// The demo's cleaning pattern along the top of the pipe (template y = 0.06 sin(45 x) over
// 0.7 m from y = −0.35 to 0.35, on a pipe of radius 0.15 m along y at x = 1 m, axis
// z = −1.37 m), the tool normal to the pipe: ~1.46 m, points 1 cm apart along the template.
path::Trajectory pipe_template() {
  const double r = 0.15, zc = -1.37;
  path::Trajectory t;
  for (int i = 0; i <= 70; ++i) {
    const double xt = 0.01 * i;
    const double dx = -0.06 * std::sin(45.0 * xt);  // left of travel (+y) is −x
    path::TrajectoryPoint p;
    p.p = Vec3(1.0 + dx, -0.35 + xt, zc + std::sqrt(r * r - dx * dx));
    p.a = -Vec3(dx, 0.0, p.p.z() - zc) / r;
    t.points.push_back(p);
  }
  path::complete_frames(t);
  return t;
}

// A pass on the bottom along x at y = 0.05 m, the tool tilted 0.01 rad sideways: on the
// elbow-up branch the forearm comes within 0.01 rad of the tool axis half way (the wrist
// singularity, wrist pitch ≈ 0), where the wrist roll must turn half a turn in a few
// centimetres. The branch is pinned as an arm standing in it would be.
path::Trajectory near_wrist_singularity() {
  path::Trajectory t;
  const double tilt = 0.01;
  for (int i = 0; i <= 50; ++i) {
    path::TrajectoryPoint p;
    p.p = Vec3(0.55 + 0.01 * i, 0.05, -1.45);
    p.a = Vec3(0, std::sin(tilt), -std::cos(tilt));
    t.points.push_back(p);
  }
  path::complete_frames(t);
  return t;
}

// The IK branch at the start of the path with the smallest |wrist pitch|.
Eigen::VectorXd branch_nearest_singularity(const motion::SmoothPath& sp) {
  const motion::PathPose p0 = sp.evaluate(0.0);
  const std::vector<IkSolution> br = solve_ik_branches(arm(), default_mount(), IkTarget{p0.p, p0.a, p0.n}, home(arm()));
  EXPECT_FALSE(br.empty());
  Eigen::VectorXd best = br.front().q;
  for (const IkSolution& b : br)
    if (std::abs(b.q[4]) < std::abs(best[4])) best = b.q;
  return best;
}

// The largest ratio of each joint's |q̇| and |q̈| to its limit, by plain central
// differences of IK on the output samples (on the result's branch), on the uniform part
// of the time grid (the shorter last step left out).
struct Rates {
  double velocity = 0.0, accel = 0.0;
  std::string where;
};

Rates joint_rates(const TimeOptimalResult& r) {
  SolveOptions o;
  o.q_current = r.joints.samples.front().q;
  const JointTrajectory jt = solve_joint_trajectory(arm(), default_mount(), r.timed, o);
  const double h = 1.0 / r.timed.timing.rate;
  Rates out;
  const std::size_t n = jt.samples.size();
  for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(jt.samples[k].status, IkStatus::kSolved) << "sample " << k;
  for (std::size_t k = 1; k + 2 < n; ++k) {
    for (std::size_t j = 0; j < arm().dof(); ++j) {
      const double qm = jt.samples[k - 1].q[j], q0 = jt.samples[k].q[j], qp = jt.samples[k + 1].q[j];
      const double vel = std::abs(qp - qm) / (2 * h) / arm().joints[j].velocity;
      const double acc = std::abs(qp - 2 * q0 + qm) / (h * h) / arm().joints[j].acceleration;
      if (vel > out.velocity) out.velocity = vel;
      if (acc > out.accel) {
        out.accel = acc;
        out.where = arm().joints[j].name + " at t = " + std::to_string(jt.samples[k].t);
      }
    }
  }
  return out;
}

// The tool's largest |p̈| by central differences of the output positions.
double max_tool_accel(const motion::TimedTrajectory& timed) {
  const double h = 1.0 / timed.timing.rate;
  double m = 0.0;
  for (std::size_t k = 1; k + 2 < timed.samples.size(); ++k)
    m = std::max(m, (timed.samples[k + 1].p - 2 * timed.samples[k].p + timed.samples[k - 1].p).norm() / (h * h));
  return m;
}

// Without a margin, the joint limits hold at the stations (and within 1 % at probes
// between them); between stations q' and q'' of the path change, and 100 Hz differences
// of IK (converged to ~1e-10 rad) add their own error: seen up to 1.7 % over here.
constexpr double kBetweenStations = 0.03;

TEST(TimeOptimalTest, StraightPassIsTheAnalyticTrapezoid) {
  const motion::SmoothPath sp =
      motion::smooth_path(bottom_polyline({Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45)}));
  TimeOptimalOptions o;
  o.speed = 0.05;
  const double L = time_optimal(sp, arm(), default_mount(), o).report.length;
  EXPECT_NEAR(L, std::sqrt(0.2 * 0.2 + 0.4 * 0.4), 1e-9);
  // 40 stations, and the acceleration that reaches the speed exactly at the second: the
  // trapezoid's bends fall on stations, where the profile (x = ṡ² linear in s between
  // stations) is exact.
  o.step = L / 40;
  o.accel = o.speed * o.speed / (4 * o.step);
  const TimeOptimalResult r = time_optimal(sp, arm(), default_mount(), o);
  const double V = o.speed, A = o.accel;
  ASSERT_EQ(r.report.station_s.size(), 41u);
  for (std::size_t i = 0; i < r.report.station_s.size(); ++i) {
    const double si = r.report.station_s[i];
    const double expected = std::min({V, std::sqrt(2 * A * si), std::sqrt(std::max(0.0, 2 * A * (L - si)))});
    EXPECT_NEAR(r.report.station_speed[i], expected, 1e-9) << "station " << i;
  }
  const double T = L / V + V / A;
  EXPECT_NEAR(r.report.duration, T, 1e-9);
  EXPECT_NEAR(r.timed.duration(), T, 1e-9);
  for (const motion::TimedSample& s : r.timed.samples)
    EXPECT_NEAR(s.speed, std::min({V, A * s.t, A * (T - s.t)}), 1e-9) << "t = " << s.t;
  // Below speed only while starting and stopping, held by the tool's acceleration.
  ASSERT_EQ(r.report.slow.size(), 2u) << r.report.summary();
  for (const SlowStretch& st : r.report.slow) EXPECT_EQ(st.limit.kind, TimingLimit::Kind::kToolAccel);
  EXPECT_NEAR(r.report.slow[0].s_begin, 0.0, 1e-12);
  EXPECT_NEAR(r.report.slow[1].s_end, L, 1e-12);
  EXPECT_NEAR(r.report.at_speed_fraction, 36.0 / 40.0, 1e-9);
  EXPECT_EQ(r.report.unreachable_stations, 0u);
  EXPECT_EQ(r.report.slow[0].limit.describe(), "tool acceleration");
}

TEST(TimeOptimalTest, EveryJointWithinItsLimitsByFiniteDifferences) {
  // Near the wrist singularity (wrist roll binds); a fast pass (every joint pressed); the
  // demo-sized template on the pipe (curvature and the path's end).
  struct Case {
    const char* name;
    path::Trajectory trajectory;
    double speed, accel;
    bool pin;
  };
  const std::vector<Case> cases = {
      {"near singularity", near_wrist_singularity(), 0.05, 0.1, true},
      {"fast pass", bottom_polyline({Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45)}), 2.0, 5.0, false},
      {"pipe template", pipe_template(), 0.05, 0.1, false},
  };
  for (const Case& c : cases) {
    const motion::SmoothPath sp = motion::smooth_path(c.trajectory);
    TimeOptimalOptions o;
    o.speed = c.speed;
    o.accel = c.accel;
    if (c.pin) o.solve.q_current = branch_nearest_singularity(sp);
    // The limits as they are (no margin): within kBetweenStations.
    o.joint_margin = 0.0;
    const TimeOptimalResult bare = time_optimal(sp, arm(), default_mount(), o);
    EXPECT_EQ(bare.report.unreachable_stations, 0u) << c.name;
    const Rates rates = joint_rates(bare);
    EXPECT_LE(rates.velocity, 1.0 + kBetweenStations) << c.name;
    EXPECT_LE(rates.accel, 1.0 + kBetweenStations) << c.name << ": " << rates.where;
    // Something binds: the timing is not merely slow.
    EXPECT_GT(std::max(rates.velocity, rates.accel), 0.95) << c.name;
    // With the default margin: within the limits, and the project's validation passes.
    o.joint_margin = TimeOptimalOptions{}.joint_margin;
    const TimeOptimalResult r = time_optimal(sp, arm(), default_mount(), o);
    const Rates kept = joint_rates(r);
    EXPECT_LE(kept.velocity, 1.0) << c.name;
    EXPECT_LE(kept.accel, 1.0) << c.name << ": " << kept.where;
    const auto issue = find_violation(arm(), r.joints);
    EXPECT_FALSE(issue) << c.name << ": " << issue->message();
    EXPECT_LE(max_tool_accel(r.timed), o.accel * (1.0 + 1e-3)) << c.name;
    std::printf("%s: joints' |qd|, |qdd| / limit, max: %.4f, %.4f (no margin), %.4f, %.4f (default margin)\n", c.name,
                rates.velocity, rates.accel, kept.velocity, kept.accel);
    for (std::size_t k = 0; k < r.timed.samples.size(); ++k) {
      EXPECT_LE(r.timed.samples[k].speed, o.speed * (1 + 1e-12)) << c.name;
      if (k > 0) {
        EXPECT_GT(r.timed.samples[k].t, r.timed.samples[k - 1].t) << c.name;
      }
    }
    EXPECT_EQ(r.timed.samples.front().speed, 0.0);
    EXPECT_EQ(r.timed.samples.back().speed, 0.0);
  }
}

// The fastest timing a plain dynamic programme finds on a fine grid of (s, ṡ), using only
// the limits: stations h apart, speeds in K levels up to the requested one, constant
// acceleration between stations; each transition must keep the tool speed, the tool's
// |p̈| and every joint's |q̇| and |q̈| within bounds at both of its stations, with q', q''
// from IK on the same grid by central differences, p'' from positions by differences.
double dynamic_programme_duration(const motion::SmoothPath& sp, const Eigen::VectorXd& q_start, double V, double A,
                                  double h_target, int K) {
  // Arc length by 0.05 mm chords.
  std::vector<double> us, ss;
  const int fine = static_cast<int>(std::ceil(sp.u_max() / 5e-5));
  Vec3 prev = sp.evaluate(0.0).p;
  for (int k = 0; k <= fine; ++k) {
    const double u = sp.u_max() * k / fine;
    const Vec3 p = sp.evaluate(u).p;
    us.push_back(u);
    ss.push_back(k == 0 ? 0.0 : ss.back() + (p - prev).norm());
    prev = p;
  }
  const double L = ss.back();
  const int M = static_cast<int>(std::ceil(L / h_target));
  const double h = L / M;
  auto pose_at = [&](double s) {
    s = std::clamp(s, 0.0, L);
    const std::size_t j = std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(ss.begin(), ss.end(), s) - ss.begin()), ss.size() - 1);
    const double f = j == 0 ? 0.0 : (s - ss[j - 1]) / (ss[j] - ss[j - 1]);
    return sp.evaluate(j == 0 ? us[0] : us[j - 1] + f * (us[j] - us[j - 1]));
  };
  // Grid points −1 .. M + 1 (one beyond each end, on the extension of the path's ends, for
  // central differences there).
  std::vector<Vec3> p(M + 3);
  std::vector<Eigen::VectorXd> q(M + 3);
  Eigen::VectorXd seed = q_start;
  for (int i = 0; i <= M; ++i) {
    const motion::PathPose pose = pose_at(i * h);
    const IkSolution sol = solve_ik(arm(), default_mount(), IkTarget{pose.p, pose.a, pose.n}, seed);
    EXPECT_EQ(sol.status, IkStatus::kSolved) << "DP grid point " << i;
    seed = sol.q;
    p[i + 1] = pose.p;
    q[i + 1] = sol.q;
  }
  p[0] = 2 * p[1] - p[2];
  q[0] = 2 * q[1] - q[2];
  p[M + 2] = 2 * p[M + 1] - p[M];
  q[M + 2] = 2 * q[M + 1] - q[M];
  std::vector<double> kappa(M + 1);
  std::vector<Eigen::VectorXd> d1(M + 1), d2(M + 1);
  for (int i = 0; i <= M; ++i) {
    kappa[i] = ((p[i + 2] - 2 * p[i + 1] + p[i]) / (h * h)).norm();
    d1[i] = (q[i + 2] - q[i]) / (2 * h);
    d2[i] = (q[i + 2] - 2 * q[i + 1] + q[i]) / (h * h);
  }
  auto ok = [&](int i, double v, double u) {
    if (v > V * (1 + 1e-12)) return false;
    if (std::hypot(u, kappa[i] * v * v) > A) return false;
    for (std::size_t j = 0; j < arm().dof(); ++j) {
      if (std::abs(d1[i][j] * v) > arm().joints[j].velocity) return false;
      if (std::abs(d1[i][j] * u + d2[i][j] * v * v) > arm().joints[j].acceleration) return false;
    }
    return true;
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(K + 1, inf), next(K + 1);
  cost[0] = 0.0;
  for (int i = 0; i < M; ++i) {
    std::fill(next.begin(), next.end(), inf);
    for (int a = 0; a <= K; ++a) {
      if (cost[a] == inf) continue;
      const double va = V * a / K;
      for (int b = 0; b <= K; ++b) {
        const double vb = V * b / K;
        if (va + vb <= 0.0) continue;
        const double u = (vb * vb - va * va) / (2 * h);
        const double t = cost[a] + 2 * h / (va + vb);
        if (t < next[b] && ok(i, va, u) && ok(i + 1, vb, u)) next[b] = t;
      }
    }
    cost.swap(next);
  }
  return cost[0];
}

TEST(TimeOptimalTest, DurationWithinTenPercentOfABruteForceBound) {
  const motion::SmoothPath sp = motion::smooth_path(near_wrist_singularity());
  TimeOptimalOptions o;
  o.speed = 0.05;
  o.accel = 0.1;
  o.joint_margin = 0.0;  // the limits as the programme below uses them
  o.solve.q_current = branch_nearest_singularity(sp);
  const TimeOptimalResult r = time_optimal(sp, arm(), default_mount(), o);
  const double dp = dynamic_programme_duration(sp, r.joints.samples.front().q, o.speed, o.accel, 2.5e-3, 100);
  ASSERT_TRUE(std::isfinite(dp));
  EXPECT_LE(r.report.duration, 1.1 * dp) << "DP " << dp;
  EXPECT_GE(r.report.duration, dp / 1.1) << "DP " << dp;
  std::printf("time-optimal %.3f s, dynamic programme %.3f s\n", r.report.duration, dp);
}

TEST(TimeOptimalTest, ToolAccelerationMagnitudeWithinTheLimitInACorner) {
  // A right-angle corner on the bottom, smoothed (2 mm): tangential and centripetal
  // acceleration meet in it.
  const motion::SmoothPath sp = motion::smooth_path(
      bottom_polyline({Vec3(0.65, -0.2, -1.45), Vec3(0.85, 0.0, -1.45), Vec3(0.65, 0.2, -1.45)}));
  TimeOptimalOptions o;
  o.speed = 0.05;
  o.accel = 0.1;
  const TimeOptimalResult r = time_optimal(sp, arm(), default_mount(), o);
  const double a_max = max_tool_accel(r.timed);
  // 100 Hz differences of the positions: second order, (ω h)² / 12 ≈ 2e-4 relative in
  // the corner; the limit itself by the polygon, which is inside the disk.
  EXPECT_LE(a_max, o.accel * (1 + 1e-3));
  EXPECT_GT(a_max, 0.9 * o.accel);  // it does press on the limit
  // The corner is slow, the rest at speed; the corner's limit is the tool's acceleration.
  bool corner = false;
  for (const SlowStretch& st : r.report.slow)
    corner = corner || (st.s_begin > 0.1 && st.s_end < r.report.length - 0.1 && st.limit.kind == TimingLimit::Kind::kToolAccel);
  EXPECT_TRUE(corner) << r.report.summary();
  // motion::time_path bounds the magnitude too, on its 1 mm table (its samples' differences
  // within a few percent of the limit).
  motion::TimingOptions to;
  to.speed = o.speed;
  to.accel = o.accel;
  std::printf("corner: |p''| max %.4f m/s^2 (time_path: %.4f) for a limit of %.4f\n", a_max,
              max_tool_accel(motion::time_path(sp, to)), o.accel);
}

TEST(TimeOptimalTest, SlowsOnlyNearTheWristSingularityAndNamesTheJoint) {
  const motion::SmoothPath sp = motion::smooth_path(near_wrist_singularity());
  TimeOptimalOptions o;
  o.speed = 0.05;
  o.accel = 0.1;
  o.solve.q_current = branch_nearest_singularity(sp);
  const TimeOptimalResult r = time_optimal(sp, arm(), default_mount(), o);
  // At the requested speed on most of the path: all but starting, stopping and ~3 cm in
  // the middle.
  EXPECT_GT(r.report.at_speed_fraction, 0.8) << r.report.summary();
  // Where it is slow in the middle, the wrist roll's velocity holds it.
  bool wrist = false;
  for (const SlowStretch& st : r.report.slow) {
    if (st.s_begin > 0.05 && st.s_end < r.report.length - 0.05) {
      EXPECT_EQ(st.limit.joint_name, "wrist_roll") << r.report.summary();
      EXPECT_GT(st.s_begin, 0.15);
      EXPECT_LT(st.s_end, 0.35);
      wrist = wrist || st.limit.kind == TimingLimit::Kind::kJointVelocity;
    }
  }
  EXPECT_TRUE(wrist) << r.report.summary();
  EXPECT_NE(r.report.summary().find("joint 'wrist_roll' velocity"), std::string::npos) << r.report.summary();
  // The uniform slow-down runs the whole pass at the speed the singular stretch needs.
  motion::TimingOptions to;
  to.speed = o.speed;
  to.accel = o.accel;
  const SlowDownResult uniform = slow_down(arm(), default_mount(), motion::time_path(sp, to), o.solve);
  EXPECT_LT(uniform.factor, 0.5);
  EXPECT_LT(r.report.duration, 0.5 * uniform.timed.duration());
  std::printf("near the singularity: %.2f s (at speed on %.0f %% of the path) vs slow_down x%.3f %.2f s\n%s",
              r.report.duration, 100 * r.report.at_speed_fraction, uniform.factor, uniform.timed.duration(),
              r.report.summary().c_str());
}

std::string error_of(const motion::SmoothPath& sp, const TimeOptimalOptions& o) {
  try {
    time_optimal(sp, arm(), default_mount(), o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(TimeOptimalTest, BadInputIsAnInputErrorNamingTheValue) {
  const motion::SmoothPath sp =
      motion::smooth_path(bottom_polyline({Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45)}));
  for (const double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    TimeOptimalOptions o;
    o.speed = bad;
    EXPECT_NE(error_of(sp, o).find("speed"), std::string::npos) << bad;
    o = {};
    o.accel = bad;
    EXPECT_NE(error_of(sp, o).find("acceleration"), std::string::npos) << bad;
    o = {};
    o.rate = bad;
    EXPECT_NE(error_of(sp, o).find("rate"), std::string::npos) << bad;
    o = {};
    o.step = bad;
    EXPECT_NE(error_of(sp, o).find("step"), std::string::npos) << bad;
    o = {};
    o.joint_margin = bad == 0.0 ? 1.0 : bad;
    EXPECT_NE(error_of(sp, o).find("joint margin"), std::string::npos) << bad;
  }
  EXPECT_NE(error_of(motion::SmoothPath{}, {}).find("empty"), std::string::npos);
  // Shorter than a station step: still from rest to rest, as the trapezoid (a triangle here).
  const motion::SmoothPath tiny =
      motion::smooth_path(bottom_polyline({Vec3(0.8, 0.0, -1.45), Vec3(0.805, 0.0, -1.45)}, 0.001));
  const TimeOptimalResult short_one = time_optimal(tiny, arm(), default_mount());
  EXPECT_NEAR(short_one.report.duration, 2 * std::sqrt(0.005 / 0.1), 1e-6);
  // A single point: one sample, at rest.
  path::Trajectory one;
  one.points.push_back(path::TrajectoryPoint{});
  one.points[0].p = Vec3(0.8, 0.0, -1.45);
  one.points[0].a = Vec3(0, 0, -1);
  path::complete_frames(one);
  const TimeOptimalResult r = time_optimal(motion::smooth_path(one), arm(), default_mount());
  ASSERT_EQ(r.timed.samples.size(), 1u);
  EXPECT_EQ(r.timed.samples[0].speed, 0.0);
  EXPECT_EQ(r.joints.samples.size(), 1u);
}

}  // namespace
}  // namespace aimpath::arm

namespace aimpath::arm {
namespace {

// The time-optimal timing has no jerk limit (s̈ steps at the stations): one asked for is
// checked on its samples, not dropped. A trapezoid's acceleration step of A shows in the
// third differences at rate 1/h as up to A/h (10 m/s³ here), far above 0.5 m/s³; on a
// straight pass they never exceed 2A/h (s̈ within ±A).
TEST(TimeOptimalTest, AJerkLimitIsCheckedNotDropped) {
  const motion::SmoothPath sp =
      motion::smooth_path(bottom_polyline({Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45)}));
  TimeOptimalOptions o;
  o.speed = 0.05;
  o.accel = 0.1;
  o.jerk = 0.5;
  try {
    time_optimal(sp, arm(), default_mount(), o);
    ADD_FAILURE() << "a jerk limit the s'' steps break was not refused";
  } catch (const ProcessingError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("jerk limit 0.5 m/s^3"), std::string::npos) << what;
    EXPECT_NE(what.find("at sample"), std::string::npos) << what;
  }
  o.jerk = 2.0 * o.accel * o.rate * 1.01;
  const TimeOptimalResult r = time_optimal(sp, arm(), default_mount(), o);
  EXPECT_EQ(r.timed.timing.jerk, o.jerk);
  for (const double bad : {-1.0, std::nan("")}) {
    o.jerk = bad;
    EXPECT_NE(error_of(sp, o).find("jerk"), std::string::npos) << bad;
  }
}

}  // namespace
}  // namespace aimpath::arm
