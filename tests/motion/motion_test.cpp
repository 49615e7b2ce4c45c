// Smoothing and timing against analytic ground truth: polynomials a cubic B-spline must
// reproduce, derivatives against finite differences, the deviation bound checked by brute
// force against the polyline, speed/acceleration limits on every sample.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "aimpath/core/error.hpp"
#include "aimpath/motion/bspline.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::motion {
namespace {

// Double rounding over a few hundred operations on unit-size values.
constexpr double kExact = 1e-9;

path::Trajectory polyline(const std::vector<Vec3>& p, Vec3 a = Vec3(0, 0, -1)) {
  path::Trajectory t;
  for (const Vec3& x : p) {
    path::TrajectoryPoint pt;
    pt.p = x;
    pt.a = a;
    t.points.push_back(pt);
  }
  if (p.size() > 1) {
    // A frame for every point: n along the next step projected ⟂ a.
    for (std::size_t i = 0; i < t.points.size(); ++i) {
      const std::size_t j = std::min(i + 1, p.size() - 1), k = j == i ? i - 1 : i;
      Vec3 d = p[j] - p[k];
      d -= d.dot(a) * a;
      t.points[i].n = d.norm() > 0 ? d.normalized() : Vec3(1, 0, 0);
      t.points[i].o = a.cross(t.points[i].n);
    }
  } else {
    t.points[0].n = Vec3(1, 0, 0);
    t.points[0].o = a.cross(t.points[0].n);
  }
  return t;
}

double distance_to_polyline(const Vec3& x, const std::vector<Vec3>& p) {
  double best = (x - p[0]).norm();
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const Vec3 d = p[i + 1] - p[i];
    const double l2 = d.squaredNorm();
    const double t = l2 > 0 ? std::clamp((x - p[i]).dot(d) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, (x - p[i] - t * d).norm());
  }
  return best;
}

// Brute force: the spline sampled every 0.1 mm, each sample's distance to the polyline.
double max_spline_to_polyline(const SmoothPath& s, const std::vector<Vec3>& p) {
  double worst = 0.0;
  const int n = std::max(10, static_cast<int>(s.u_max() / 1e-4));
  for (int i = 0; i <= n; ++i) worst = std::max(worst, distance_to_polyline(s.evaluate(s.u_max() * i / n).p, p));
  return worst;
}

TEST(BSplineTest, ReproducesACubicPolynomialExactly) {
  // A cubic polynomial lies in the spline space for any knots: the fit must be exact.
  std::vector<double> u;
  Eigen::MatrixXd data(41, 2);
  for (int i = 0; i <= 40; ++i) {
    const double x = i / 40.0;
    u.push_back(x);
    data.row(i) << 1 + 2 * x - 3 * x * x + 0.5 * x * x * x, std::sin(0.0) + x;
  }
  const BSpline s = fit_bspline(u, data, clamped_knots(0, 1, {0.2, 0.45, 0.7}));
  for (int i = 0; i <= 100; ++i) {
    const double x = i / 100.0;
    const Eigen::VectorXd c = s.evaluate(x);
    EXPECT_NEAR(c[0], 1 + 2 * x - 3 * x * x + 0.5 * x * x * x, 1e-7);
    EXPECT_NEAR(c[1], x, 1e-7);
    const auto all = s.evaluate_all(x);
    EXPECT_NEAR(all(1, 0), 2 - 6 * x + 1.5 * x * x, 1e-6);
    EXPECT_NEAR(all(2, 0), -6 + 3 * x, 1e-5);
  }
}

TEST(BSplineTest, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-1, 1);
  BSpline s;
  s.knots = clamped_knots(0, 2, {0.3, 0.9, 1.0, 1.6});
  s.control = Eigen::MatrixXd(8, 3);
  for (int i = 0; i < 8; ++i) s.control.row(i) << d(rng), d(rng), d(rng);
  const double h = 1e-6;  // central differences: error O(h²) ≈ 1e-12, rounding 1e-10/h
  for (double u : {0.1, 0.5, 0.95, 1.3, 1.9}) {
    const Eigen::VectorXd fd1 = (s.evaluate(u + h) - s.evaluate(u - h)) / (2 * h);
    const Eigen::VectorXd fd2 = (s.evaluate(u + h, 1) - s.evaluate(u - h, 1)) / (2 * h);
    EXPECT_LT((fd1 - s.evaluate(u, 1)).norm(), 1e-6);
    EXPECT_LT((fd2 - s.evaluate(u, 2)).norm(), 1e-5);
  }
  EXPECT_LT((s.evaluate(0) - s.control.row(0).transpose()).norm(), kExact);
  EXPECT_LT((s.evaluate(2) - s.control.row(7).transpose()).norm(), kExact);
}

TEST(SmoothTest, StraightLineStaysOnTheLine) {
  std::vector<Vec3> p;
  for (int i = 0; i <= 50; ++i) p.push_back(Vec3(0.5 + 0.01 * i, 0.2, -1.5));
  const SmoothPath s = smooth_path(polyline(p));
  EXPECT_LT(s.max_deviation, 1e-9);
  EXPECT_NEAR(s.u_max(), 0.5, kExact);
  for (int i = 0; i <= 20; ++i) {
    const PathPose pose = s.evaluate(0.5 * i / 20);
    EXPECT_NEAR(pose.p.y(), 0.2, kExact);
    EXPECT_NEAR(pose.p.z(), -1.5, kExact);
    EXPECT_NEAR(pose.n.x(), 1.0, 1e-9);
    EXPECT_NEAR(pose.a.z(), -1.0, 1e-9);
  }
}

TEST(SmoothTest, DeviationBoundHoldsOnRandomZigzagAndCorners) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-0.05, 0.05);
  for (double tol : {2e-3, 5e-4}) {
    std::vector<Vec3> p;
    for (int i = 0; i < 60; ++i) p.push_back(Vec3(0.02 * i + d(rng), d(rng), -1.5 + 0.2 * d(rng)));
    // A right-angle corner and a hairpin.
    for (int i = 1; i <= 10; ++i) p.push_back(p.back() + Vec3(0, 0.03, 0));
    for (int i = 1; i <= 10; ++i) p.push_back(p.back() + Vec3(-0.03, 0.0, 0));
    p.push_back(p.back() + Vec3(0, 0.001, 0));
    for (int i = 1; i <= 10; ++i) p.push_back(p.back() + Vec3(0.03, 0.0, 0));
    SmoothOptions o;
    o.tolerance = tol;
    const SmoothPath s = smooth_path(polyline(p), o);
    EXPECT_LE(s.max_deviation, tol);
    // Brute force, sampled densely: the sampled check may miss a peak between its three
    // probes per segment, so allow 10 % over the bound.
    EXPECT_LE(max_spline_to_polyline(s, p), tol * 1.1) << tol;
    for (const Vec3& x : p) {  // every planned point near the curve
      double best = 1e9;
      for (int i = 0; i <= 20000; ++i) best = std::min(best, (s.evaluate(s.u_max() * i / 20000).p - x).norm());
      EXPECT_LE(best, tol * 1.1);
    }
  }
}

TEST(SmoothTest, DuplicatesSinglePointAndClosedPath) {
  std::vector<Vec3> p = {Vec3(0, 0, -1), Vec3(0, 0, -1), Vec3(0.1, 0, -1), Vec3(0.1, 0, -1),
                         Vec3(0.1, 0.1, -1), Vec3(0, 0.1, -1), Vec3(0, 0, -1)};
  const SmoothPath closed = smooth_path(polyline(p));
  EXPECT_EQ(closed.duplicates_removed, 2u);
  EXPECT_LT((closed.evaluate(0).p - p.front()).norm(), kExact);
  EXPECT_LT((closed.evaluate(closed.u_max()).p - p.back()).norm(), kExact);
  EXPECT_LE(max_spline_to_polyline(closed, p), 2e-3 * 1.1);

  const SmoothPath single = smooth_path(polyline({Vec3(1, 2, 3), Vec3(1, 2, 3)}));
  EXPECT_TRUE(single.single);
  const TimedTrajectory t = time_path(single, {});
  ASSERT_EQ(t.samples.size(), 1u);
  EXPECT_EQ(t.samples[0].t, 0.0);
  EXPECT_LT((t.samples[0].p - Vec3(1, 2, 3)).norm(), kExact);

  EXPECT_THROW(smooth_path(path::Trajectory{}), InputError);
  path::Trajectory bad = polyline({Vec3(0, 0, 0), Vec3(1, 0, 0)});
  bad.points[1].p.x() = NAN;
  EXPECT_THROW(smooth_path(bad), InputError);
  bad = polyline({Vec3(0, 0, 0), Vec3(1, 0, 0)});
  bad.points[0].a = Vec3(0, 0, 2);
  EXPECT_THROW(smooth_path(bad), InputError);
  SmoothOptions o;
  o.tolerance = 0;
  EXPECT_THROW(smooth_path(polyline({Vec3(0, 0, 0), Vec3(1, 0, 0)}), o), InputError);
}

TEST(SmoothTest, OrientationIsContinuousAcrossAFaceJump) {
  // The approach axis jumps by 20° between two points (a triangle edge in face mode):
  // the smoothed a must turn gradually, never by more than a few degrees per millimetre.
  path::Trajectory t = polyline([] {
    std::vector<Vec3> p;
    for (int i = 0; i <= 40; ++i) p.push_back(Vec3(0.005 * i, 0, -1.5));
    return p;
  }());
  const Vec3 tilted = Vec3(std::sin(0.35), 0, -std::cos(0.35));
  for (std::size_t i = 20; i < t.points.size(); ++i) {
    t.points[i].a = tilted;
    t.points[i].n = Vec3(std::cos(0.35), 0, std::sin(0.35));
    t.points[i].o = t.points[i].a.cross(t.points[i].n);
  }
  const SmoothPath s = smooth_path(t);
  Vec3 prev = s.evaluate(0).a;
  double worst = 0;
  for (int i = 1; i <= 2000; ++i) {
    const PathPose pose = s.evaluate(s.u_max() * i / 2000);
    worst = std::max(worst, std::acos(std::clamp(pose.a.dot(prev), -1.0, 1.0)));
    prev = pose.a;
    EXPECT_NEAR(pose.a.norm(), 1.0, 1e-12);
    EXPECT_NEAR(pose.n.dot(pose.a), 0.0, 1e-12);
  }
  // 0.1 mm steps; a 20° jump spread over ≥ one 5 mm segment gives ≤ 0.4° per step.
  EXPECT_LT(worst, 0.5 * M_PI / 180.0);
}

std::vector<Vec3> circle_path(double r, int n) {
  std::vector<Vec3> p;
  for (int i = 0; i <= n; ++i) {
    const double t = 2 * M_PI * i / n;
    p.push_back(Vec3(1 + r * std::cos(t), r * std::sin(t), -1.5));
  }
  return p;
}

void expect_limits(const TimedTrajectory& t, const SmoothPath& s, const TimingOptions& o) {
  ASSERT_GE(t.samples.size(), 2u);
  EXPECT_EQ(t.samples.front().t, 0.0);
  EXPECT_EQ(t.samples.front().speed, 0.0);
  EXPECT_EQ(t.samples.back().speed, 0.0);
  EXPECT_LT((t.samples.front().p - s.evaluate(0).p).norm(), kExact);
  EXPECT_LT((t.samples.back().p - s.evaluate(s.u_max()).p).norm(), kExact);
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const TimedSample& x = t.samples[i];
    EXPECT_LE(x.speed, o.speed * (1 + 1e-12)) << i;
    EXPECT_NEAR(x.a.norm(), 1.0, 1e-12);
    if (i == 0) continue;
    const TimedSample& w = t.samples[i - 1];
    const double dt = x.t - w.t;
    ASSERT_GT(dt, 0.0) << i;
    EXPECT_LE(dt, 1.0 / o.rate + 1e-12);
    // Tangential acceleration: the profile is piecewise constant-acceleration, so the speed
    // change over a step is at most accel·dt (plus rounding).
    EXPECT_LE(std::abs(x.speed - w.speed), o.accel * dt * (1 + 1e-9) + 1e-12) << i;
    // The distance travelled matches the speeds: the trapezoid rule errs by at most
    // accel·dt²/4 when |dv/dt| <= accel (the worst case: the acceleration flips mid-step).
    EXPECT_NEAR((x.s - w.s), 0.5 * (x.speed + w.speed) * dt, o.accel * dt * dt / 4 + 1e-12) << i;
  }
  // Centripetal acceleration v²κ: the normal part of the sampled positions' second
  // difference.
  for (std::size_t i = 1; i + 1 < t.samples.size(); ++i) {
    const auto& a = t.samples[i - 1];
    const auto& b = t.samples[i];
    const auto& c = t.samples[i + 1];
    const double h1 = b.t - a.t, h2 = c.t - b.t;
    const Vec3 acc = 2.0 * ((c.p - b.p) / h2 - (b.p - a.p) / h1) / (h1 + h2);
    const Vec3 tangent = b.v.norm() > 0 ? Vec3(b.v.normalized()) : Vec3::Zero();
    const double normal = (acc - acc.dot(tangent) * tangent).norm();
    // Finite differences over 10 ms on a path whose curvature changes: 5 % + 1 mm/s².
    EXPECT_LE(normal, o.accel * 1.05 + 1e-3) << i;
  }
}

TEST(TimingTest, StraightLineIsTrapezoidal) {
  std::vector<Vec3> p = {Vec3(0, 0, -1.5), Vec3(0.5, 0, -1.5)};
  const SmoothPath s = smooth_path(polyline(p));
  TimingOptions o;
  o.speed = 0.1;
  o.accel = 0.2;
  o.rate = 100;
  const TimedTrajectory t = time_path(s, o);
  expect_limits(t, s, o);
  // Trapezoid: ramps of v/A = 0.5 s covering v²/(2A) = 0.025 m each, cruise 0.45 m / 0.1.
  EXPECT_NEAR(t.duration(), 2 * 0.5 + 0.45 / 0.1, 1e-3);
  EXPECT_NEAR(t.length, 0.5, 1e-9);
  double vmax = 0;
  for (const auto& x : t.samples) vmax = std::max(vmax, x.speed);
  EXPECT_NEAR(vmax, 0.1, 1e-12);
}

TEST(TimingTest, CircleRespectsCurvatureLimit) {
  const std::vector<Vec3> p = circle_path(0.1, 200);
  const SmoothPath s = smooth_path(polyline(p));
  TimingOptions o;
  o.speed = 0.3;  // v²/r = 0.9 > accel: the curve must slow the tool to sqrt(A r) ≈ 0.2236
  o.accel = 0.5;
  const TimedTrajectory t = time_path(s, o);
  expect_limits(t, s, o);
  double vmax = 0;
  for (const auto& x : t.samples) vmax = std::max(vmax, x.speed);
  EXPECT_LT(vmax, std::sqrt(0.5 * 0.1) * 1.02);
  EXPECT_GT(vmax, std::sqrt(0.5 * 0.1) * 0.95);
  EXPECT_NEAR(t.length, 2 * M_PI * 0.1, 2e-3);
}

TEST(TimingTest, AccelerationMagnitudeWithinTheLimitInCorners) {
  // A zigzag of right-angle and sharper corners, smoothed (2 mm): the tool speeds up out
  // of each corner while its centripetal acceleration is still high.
  const std::vector<Vec3> p = {Vec3(0, 0, -1.5), Vec3(0.2, 0, -1.5), Vec3(0.2, 0.2, -1.5), Vec3(0.35, 0.05, -1.5),
                               Vec3(0.5, 0.2, -1.5), Vec3(0.5, 0.0, -1.5)};
  const SmoothPath s = smooth_path(polyline(p));
  TimingOptions o;
  o.speed = 0.1;
  o.accel = 0.1;
  const TimedTrajectory t = time_path(s, o);
  expect_limits(t, s, o);
  // |p̈| by central differences of the sampled positions (10 ms). The bound holds exactly
  // on the 1 mm table the profile is built on; between its entries the curvature of the
  // 2 mm corners changes, and the samples' positions (u interpolated linearly in s within
  // an entry) carry ~1e-8 m of error that a 10 ms second difference amplifies by 4/h²:
  // up to 4 % seen. Bounding each part on its own lets the vector reach √2 × the limit.
  constexpr double kFiniteDifference = 0.05;
  double a_max = 0.0;
  for (std::size_t i = 1; i + 1 < t.samples.size(); ++i) {
    const TimedSample& a = t.samples[i - 1];
    const TimedSample& b = t.samples[i];
    const TimedSample& c = t.samples[i + 1];
    const double h1 = b.t - a.t, h2 = c.t - b.t;
    const Vec3 acc = 2.0 * ((c.p - b.p) / h2 - (b.p - a.p) / h1) / (h1 + h2);
    EXPECT_LE(acc.norm(), o.accel * (1 + kFiniteDifference)) << i << " at s = " << b.s;
    a_max = std::max(a_max, acc.norm());
  }
  EXPECT_GT(a_max, 0.9 * o.accel);  // it does press on the limit
  std::printf("corners: |p''| max %.4f m/s^2 for a limit of %.4f\n", a_max, o.accel);
}

TEST(TimingTest, TimeScaleSlowsDownAndKeepsThePath) {
  std::vector<Vec3> p = circle_path(0.2, 100);
  const SmoothPath s = smooth_path(polyline(p));
  TimingOptions o;
  o.speed = 0.1;
  const TimedTrajectory t = time_path(s, o);
  const TimedTrajectory slow = time_scale(t, 0.5);
  EXPECT_NEAR(slow.duration(), 2 * t.duration(), 1e-9);
  EXPECT_NEAR(slow.timing.speed, 0.05, 1e-15);
  TimingOptions so = slow.timing;
  for (std::size_t i = 1; i < slow.samples.size(); ++i) ASSERT_GT(slow.samples[i].t, slow.samples[i - 1].t);
  for (const auto& x : slow.samples) {
    EXPECT_LE(x.speed, so.speed * (1 + 1e-9));
    // Hermite interpolation between 10 ms samples: far below the smoothing tolerance.
    EXPECT_LT(distance_to_polyline(x.p, p), 2e-3 * 1.1);
  }
  EXPECT_THROW(time_scale(t, 0.0), InputError);
  EXPECT_THROW(time_scale(t, 1.5), InputError);
}

// The jerk limit against finite differences of the samples: on a straight pass the
// tool's jerk vector is d³s/dt³ along the line, so the third differences of p bound it;
// on corners d³s/dt³ by third differences of s, and |p̈| by second differences of p. The
// S-curve of a trapezoid takes 2A/J longer on the straight pass, exactly.
TEST(TimingTest, JerkLimitHoldsByFiniteDifferences) {
  TimingOptions o;
  o.speed = 0.1;
  o.accel = 0.2;
  o.jerk = 1.0;
  {
    const std::vector<Vec3> p = {Vec3(0, 0, -1.5), Vec3(0.5, 0, -1.5)};
    const SmoothPath s = smooth_path(polyline(p));
    const TimedTrajectory t = time_path(s, o);
    TimingOptions plain = o;
    plain.jerk = 0.0;
    const TimedTrajectory trapezoid = time_path(s, plain);
    EXPECT_NEAR(t.duration(), trapezoid.duration() + 2.0 * o.accel / o.jerk, 1e-3);
    EXPECT_EQ(t.samples.front().speed, 0.0);
    EXPECT_EQ(t.samples.back().speed, 0.0);
    double j_max = 0.0, a_max = 0.0;
    const double h = 1.0 / o.rate;
    // Uniform samples only (the last step may be shorter).
    for (std::size_t i = 3; i + 1 < t.samples.size(); ++i) {
      const Vec3 d3 = t.samples[i].p - 3.0 * t.samples[i - 1].p + 3.0 * t.samples[i - 2].p - t.samples[i - 3].p;
      const Vec3 d2 = t.samples[i].p - 2.0 * t.samples[i - 1].p + t.samples[i - 2].p;
      j_max = std::max(j_max, d3.norm() / (h * h * h));
      a_max = std::max(a_max, d2.norm() / (h * h));
      EXPECT_LE(t.samples[i].speed, o.speed * (1 + 1e-12));
    }
    // Third differences average the jerk over 3 steps: within J, up to rounding of
    // positions ~1e-12 m amplified by 8/h³ (1e-5 m/s³).
    EXPECT_LE(j_max, o.jerk * (1 + 1e-6) + 1e-4);
    // The window 2A/J holds a sign change of the acceleration within it; a trapezoid's
    // ramps (0 to A) reach half the bound.
    EXPECT_GT(j_max, 0.45 * o.jerk);
    EXPECT_LE(a_max, o.accel * (1 + 1e-6));
    // At rest with no acceleration at the start: the first steps move as J t³/6.
    EXPECT_LE(t.samples[1].s, o.jerk * h * h * h / 6.0 * (1 + 1e-6) + 1e-12);
  }
  {
    const std::vector<Vec3> p = {Vec3(0, 0, -1.5), Vec3(0.2, 0, -1.5), Vec3(0.2, 0.2, -1.5), Vec3(0.35, 0.05, -1.5),
                                 Vec3(0.5, 0.2, -1.5), Vec3(0.5, 0.0, -1.5)};
    const SmoothPath s = smooth_path(polyline(p));
    o.accel = 0.1;
    const TimedTrajectory t = time_path(s, o);
    const double h = 1.0 / o.rate;
    constexpr double kFiniteDifference = 0.05;  // as AccelerationMagnitudeWithinTheLimitInCorners
    for (std::size_t i = 3; i + 1 < t.samples.size(); ++i) {
      const double d3 = t.samples[i].s - 3.0 * t.samples[i - 1].s + 3.0 * t.samples[i - 2].s - t.samples[i - 3].s;
      EXPECT_LE(std::abs(d3) / (h * h * h), o.jerk * (1 + 1e-6) + 1e-4) << i;
      const Vec3 d2 = t.samples[i].p - 2.0 * t.samples[i - 1].p + t.samples[i - 2].p;
      EXPECT_LE(d2.norm() / (h * h), o.accel * (1 + kFiniteDifference)) << i;
    }
  }
  TimingOptions bad = o;
  bad.jerk = -1.0;
  EXPECT_THROW(time_path(smooth_path(polyline({Vec3(0, 0, 0), Vec3(1, 0, 0)})), bad), InputError);
  bad.jerk = NAN;
  EXPECT_THROW(time_path(smooth_path(polyline({Vec3(0, 0, 0), Vec3(1, 0, 0)})), bad), InputError);
}

TEST(TimingTest, RejectsBadOptions) {
  const SmoothPath s = smooth_path(polyline({Vec3(0, 0, 0), Vec3(1, 0, 0)}));
  for (double bad : {0.0, -1.0, double(NAN), double(INFINITY)}) {
    TimingOptions o;
    o.speed = bad;
    EXPECT_THROW(time_path(s, o), InputError);
    o = {};
    o.accel = bad;
    EXPECT_THROW(time_path(s, o), InputError);
    o = {};
    o.rate = bad;
    EXPECT_THROW(time_path(s, o), InputError);
  }
}

TEST(TimedIoTest, RoundTripAndMalformed) {
  const SmoothPath s = smooth_path(polyline(circle_path(0.1, 30)));
  TimingOptions with_jerk;
  with_jerk.jerk = 0.7;
  TimedTrajectory t = time_path(s, with_jerk);
  // Phases round trip (the samples of a whole motion name theirs).
  for (std::size_t i = 0; i < t.samples.size(); ++i)
    t.samples[i].phase = i < 5 ? Phase::kApproach : i + 5 >= t.samples.size() ? Phase::kRetreat : Phase::kPath;
  const TimedTrajectory back = parse_timed_json(timed_to_json(t), "timed.json");
  ASSERT_EQ(back.samples.size(), t.samples.size());
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    EXPECT_EQ(back.samples[i].t, t.samples[i].t);
    EXPECT_EQ(back.samples[i].p, t.samples[i].p);
    EXPECT_EQ(back.samples[i].a, t.samples[i].a);
    EXPECT_EQ(back.samples[i].phase, t.samples[i].phase);
  }
  EXPECT_EQ(back.timing.rate, t.timing.rate);
  EXPECT_EQ(back.timing.jerk, 0.7);
  const std::string csv = timed_to_csv(t);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,s,px,py,pz,vx,vy,vz,ax,ay,az,nx,ny,nz,ox,oy,oz,speed,phase");
  EXPECT_NE(csv.find(",approach\n"), std::string::npos);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(t.samples.size() + 1));

  auto message = [](const std::string& text) {
    try {
      parse_timed_json(text, "x.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("x.json"), std::string::npos);
  EXPECT_NE(message(R"({"format":"aimpath.trajectory/1"})").find("format"), std::string::npos);
  const std::string head = R"({"format":"aimpath.timed/1","frame":"vehicle","speed":0.1,"accel":0.1,"rate_hz":100,"samples":)";
  EXPECT_NE(message(head + "[]}").find("no samples"), std::string::npos);
  const std::string s0 = R"({"t":0,"p":[0,0,0],"a":[0,0,-1],"n":[1,0,0]})";
  EXPECT_EQ(message(head + "[" + s0 + "]}"), "no error");
  EXPECT_NE(message(head + R"([{"t":0,"p":[0,0,0],"a":[0,0,-1],"n":[1,0,0],"phase":"hover"}]})")
                .find("samples[0].phase: expected \"transit\", \"approach\", \"path\" or \"retreat\", found \"hover\""),
            std::string::npos);
  EXPECT_NE(message(head + "[" + s0 + "," + s0 + "]}").find("samples[1].t: time not strictly increasing"),
            std::string::npos);
  EXPECT_NE(message(head + R"([{"t":0,"p":[0,0],"a":[0,0,-1],"n":[1,0,0]}]})").find("samples[0].p"),
            std::string::npos);
  EXPECT_NE(message(head + R"([{"t":0,"p":[0,0,0],"a":[0,0,-2],"n":[1,0,0]}]})").find("samples[0].a"),
            std::string::npos);
  TimedTrajectory nan = t;
  nan.samples[3].p.x() = NAN;
  EXPECT_THROW(timed_to_json(nan), ProcessingError);
}

}  // namespace
}  // namespace aimpath::motion
