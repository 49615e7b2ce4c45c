// The jerk limit as the magnitude of the tool's jerk vector |d³p/dt³|, against ground
// truth from the samples alone: third differences of the sampled positions at the
// controller rate (Δ³p/h³ is p⃛ averaged over 3h by a kernel of integral 1, so it is
// within the largest |p⃛| nearby), and the analytic speed bound of a curve driven at
// constant speed, v³ |d³p/ds³| <= J (|d³p/ds³|² = κ⁴ + κ'² + κ²τ²).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdio>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::motion {
namespace {

path::Trajectory polyline(const std::vector<Vec3>& p, Vec3 a = Vec3(0, 0, -1)) {
  path::Trajectory t;
  for (std::size_t i = 0; i < p.size(); ++i) {
    path::TrajectoryPoint pt;
    pt.p = p[i];
    pt.a = a;
    Vec3 d = p[std::min(i + 1, p.size() - 1)] - p[i + 1 < p.size() ? i : i - 1];
    d -= d.dot(a) * a;
    pt.n = d.norm() > 0 ? Vec3(d.normalized()) : Vec3(1, 0, 0);
    pt.o = a.cross(pt.n);
    t.points.push_back(pt);
  }
  return t;
}

// The largest |Δ³p| / h³ over four consecutive samples on the controller's grid (the last,
// shorter step left out), and the time of its middle.
struct ThirdDifference {
  double max = 0.0;
  double t = 0.0;
};

ThirdDifference max_third_difference(const TimedTrajectory& timed) {
  ThirdDifference out;
  const double h = 1.0 / timed.timing.rate;
  const auto& x = timed.samples;
  for (std::size_t i = 3; i + 1 < x.size(); ++i) {
    const double d3 = (x[i].p - 3.0 * x[i - 1].p + 3.0 * x[i - 2].p - x[i - 3].p).norm() / (h * h * h);
    if (d3 > out.max) {
      out.max = d3;
      out.t = x[i - 1].t - 0.5 * h;
    }
  }
  return out;
}

// Third differences of the samples against the limit: the check inside the timing holds
// |p⃛| <= J on a grid 4× the rate; between its points p⃛ changes with the table step it is
// in, and the samples' u(s) is linear within each 1 mm (at most) table step, whose
// velocity kinks (relative size ~ the step's change of |C'|, 1e-4 on these paths) show in
// a third difference as Δv/h². 2 % covers both; rounding of positions (1e-15 m / 1e-6 s³)
// is far below.
constexpr double kThirdDifference = 0.02;

// A straight line, a quarter circle of radius R tangent to it, a straight line again
// (κ jumps from 0 to 1/R and back; the B-spline makes it continuous, with a large κ'
// where it rises).
std::vector<Vec3> line_arc_line(double R) {
  std::vector<Vec3> p;
  for (int i = 0; i <= 40; ++i) p.push_back(Vec3(0.2 * i / 40.0, 0, -1.5));
  for (int i = 1; i <= 90; ++i) {
    const double a = M_PI / 2 * i / 90.0;
    p.push_back(Vec3(0.2 + R * std::sin(a), R - R * std::cos(a), -1.5));
  }
  for (int i = 1; i <= 40; ++i) p.push_back(Vec3(0.2 + R, R + 0.2 * i / 40.0, -1.5));
  return p;
}

TEST(TimingJerkTest, LineArcLineHoldsTheJerkMagnitude) {
  const double R = 0.05;
  // Within 0.2 mm: the spline's arc is close to the circle, so its κ is close to 1/R.
  SmoothOptions so;
  so.tolerance = 2e-4;
  const SmoothPath path = smooth_path(polyline(line_arc_line(R)), so);
  TimingOptions o;
  o.speed = 0.2;
  o.accel = 0.5;
  o.jerk = 0.5;
  // Timed for the acceleration alone, the arc is run at sqrt(A R) = 0.158 m/s, where the
  // centripetal jerk κ² v³ alone is 3.2 J; a tangential-only jerk bound leaves that speed.
  TimingOptions accel_only = o;
  accel_only.jerk = 0.0;
  const ThirdDifference before = max_third_difference(time_path(path, accel_only));
  EXPECT_GT(before.max, 3.0 * o.jerk);

  const TimedTrajectory timed = time_path(path, o);
  const ThirdDifference after = max_third_difference(timed);
  EXPECT_LE(after.max, o.jerk * (1.0 + kThirdDifference)) << "at t = " << after.t;
  // On the arc at constant speed the jerk is κ² v³: its speed there stays at or below the
  // bound (J R²)^(1/3). The S-curve's window 2A/J = 2 s is longer than the 8 cm arc takes,
  // so the arc's middle runs at the speed averaged with the slow joints (κ' large), not
  // at the bound: above a quarter of it.
  const double v_arc = std::cbrt(o.jerk * R * R);
  double v_mid = 0.0;
  for (const TimedSample& x : timed.samples)
    if (std::abs(x.s - (0.2 + M_PI / 4 * R)) < 2e-3) v_mid = std::max(v_mid, x.speed);
  EXPECT_LE(v_mid, v_arc * (1.0 + kThirdDifference));
  EXPECT_GT(v_mid, 0.25 * v_arc);
  std::printf("line-arc-line: third differences %.3f m/s^3 timed for the acceleration alone, %.3f with "
              "J = %.2f; arc middle %.4f m/s (bound %.4f), duration %.3f s (%.3f s without the jerk limit)\n",
              before.max, after.max, o.jerk, v_mid, v_arc, timed.duration(), time_path(path, accel_only).duration());
  EXPECT_EQ(timed.samples.front().speed, 0.0);
  EXPECT_EQ(timed.samples.back().speed, 0.0);
  // The acceleration bound still holds (second differences, 5 % as in the corner tests).
  const double h = 1.0 / o.rate;
  for (std::size_t i = 2; i + 1 < timed.samples.size(); ++i) {
    const auto& x = timed.samples;
    EXPECT_LE((x[i].p - 2.0 * x[i - 1].p + x[i - 2].p).norm() / (h * h), o.accel * 1.05) << i;
  }
}

// On a straight line the jerk vector is d³s/dt³ along it: the S-curve of the trapezoid,
// τ = 2A/J longer, at the full cruise speed, with the jerk reaching half the bound on its
// ramps (J/2 = A/τ) and never more than J.
TEST(TimingJerkTest, StraightLineIsTheTangentialSCurve) {
  const SmoothPath path = smooth_path(polyline({Vec3(0, 0, -1.5), Vec3(0.5, 0, -1.5)}));
  TimingOptions o;
  o.speed = 0.1;
  o.accel = 0.2;
  o.jerk = 1.0;
  TimingOptions plain = o;
  plain.jerk = 0.0;
  const TimedTrajectory trapezoid = time_path(path, plain);
  const TimedTrajectory timed = time_path(path, o);
  // The trapezoid: ramps of V/A = 0.5 s, cruise 0.45 m at 0.1 m/s.
  // (Durations to 1e-8 s: the table's arc-length sums round.)
  EXPECT_NEAR(trapezoid.duration(), 2 * 0.5 + 0.45 / 0.1, 1e-8);
  EXPECT_NEAR(timed.duration(), trapezoid.duration() + 2.0 * o.accel / o.jerk, 1e-8);
  double v_max = 0.0;
  for (const TimedSample& x : timed.samples) v_max = std::max(v_max, x.speed);
  EXPECT_NEAR(v_max, o.speed, 1e-12);
  const ThirdDifference d3 = max_third_difference(timed);
  EXPECT_LE(d3.max, o.jerk * (1.0 + 1e-6));
  EXPECT_GT(d3.max, 0.45 * o.jerk);
}

// A helix of radius R and pitch 2πc: κ = R/(R²+c²), τ = c/(R²+c²), so
// |d³p/ds³| = κ sqrt(κ² + τ²) = κ/sqrt(R²+c²). With c = √3 R it is twice κ²: a timing
// that left the torsion out would run √[3]2 = 1.26× too fast and break J by 2×.
TEST(TimingJerkTest, HelixCountsTheTorsion) {
  const double R = 0.05, c = std::sqrt(3.0) * R;
  std::vector<Vec3> p;
  for (int i = 0; i <= 720; ++i) {
    const double a = 4 * M_PI * i / 720.0;
    p.push_back(Vec3(R * std::cos(a), R * std::sin(a), -1.5 + c * a));
  }
  SmoothOptions so;
  so.tolerance = 1e-4;
  const SmoothPath path = smooth_path(polyline(p, Vec3(1, 0, 0)), so);
  const double kappa = R / (R * R + c * c);
  const double m = kappa / std::sqrt(R * R + c * c);
  ASSERT_NEAR(m, 2.0 * kappa * kappa, 1e-9);
  TimingOptions o;
  o.speed = 0.3;
  o.accel = 1.0;
  o.jerk = 0.5;
  const TimedTrajectory timed = time_path(path, o);
  const ThirdDifference d3 = max_third_difference(timed);
  EXPECT_LE(d3.max, o.jerk * (1.0 + kThirdDifference)) << "at t = " << d3.t;
  const double v_bound = std::cbrt(o.jerk / m);
  double v_max = 0.0;
  for (const TimedSample& x : timed.samples) v_max = std::max(v_max, x.speed);
  EXPECT_LE(v_max, v_bound * (1.0 + kThirdDifference));
  EXPECT_GT(v_max, 0.85 * v_bound);
}

// A circle run three times (planar, κ = 1/R, κ' = 0). Driven from rest, |p⃛| <= J keeps
// v <= v_J = (J R²)^(1/3) all along: above v_J, the tangential part s⃛ − κ²v³ within J
// needs s⃛ > 0, so s̈ only grows there, and the normal part 3κ v s̈ within J caps it; the
// speed can then never have risen through v_J. So no motion covers a stretch of length ℓ
// faster than ℓ / v_J: the middle half of the path is timed within 1.2× of that.
TEST(TimingJerkTest, ArcIsNotNeedlesslySlow) {
  const double R = 0.1;
  std::vector<Vec3> p;
  for (int i = 0; i <= 3 * 360; ++i) {
    const double a = 2 * M_PI * i / 360.0;
    p.push_back(Vec3(R * std::sin(a), R - R * std::cos(a), -1.5));
  }
  SmoothOptions so;
  so.tolerance = 1e-5;
  const SmoothPath path = smooth_path(polyline(p), so);
  TimingOptions o;
  o.speed = 0.3;
  o.accel = 0.5;
  o.jerk = 0.2;
  const TimedTrajectory timed = time_path(path, o);
  const double v_J = std::cbrt(o.jerk * R * R);
  ASSERT_LT(v_J, std::min(o.speed, std::sqrt(o.accel * R)));  // the jerk binds
  const ThirdDifference d3 = max_third_difference(timed);
  EXPECT_LE(d3.max, o.jerk * (1.0 + kThirdDifference)) << "at t = " << d3.t;
  const double L = timed.length;
  double t0 = -1.0, t1 = -1.0;
  for (const TimedSample& x : timed.samples) {
    if (t0 < 0.0 && x.s >= 0.25 * L) t0 = x.t;
    if (t1 < 0.0 && x.s >= 0.75 * L) t1 = x.t;
    EXPECT_LE(x.speed, v_J * (1.0 + kThirdDifference));
  }
  const double lower_bound = 0.5 * L / v_J;
  EXPECT_GE(t1 - t0, lower_bound * (1.0 - kThirdDifference));
  EXPECT_LE(t1 - t0, 1.2 * lower_bound);
}

TEST(TimingJerkTest, RefusesABadJerk) {
  const SmoothPath path = smooth_path(polyline({Vec3(0, 0, 0), Vec3(1, 0, 0)}));
  for (double bad : {-1.0, double(NAN), double(INFINITY)}) {
    TimingOptions o;
    o.jerk = bad;
    EXPECT_THROW(time_path(path, o), InputError) << bad;
  }
}

}  // namespace
}  // namespace aimpath::motion
