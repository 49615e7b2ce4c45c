// Approach and retreat against the geometry they must have, checked by forward kinematics:
// every approach sample on the line p0 − λ·a0 with λ from the standoff down to 0 and the
// tool's a held at a0, every retreat sample on the line from the last point back out, the
// path's joints unchanged between them, the phases in order, the junctions on the
// controller's grid, the tool's speed along the lines within the approach speed by finite
// differences of FK, and the whole motion valid under the joint limits.
#include <gtest/gtest.h>

#include <cmath>

#include "aimpath/arm/approach.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::arm {
namespace {

// IK's accept tolerances (IkOptions): FK of a solved sample is this close to its target.
constexpr double kPositionTol = 1e-4;  // m
constexpr double kAngleTol = 1e-3;     // rad

// A pass along y on the bottom with the tool tilted 16.7° about y (a ⟂ n, not vertical).
path::Trajectory tilted_pass() {
  path::Trajectory t;
  const Vec3 a = Vec3(0.3, 0.0, -1.0).normalized();
  for (int i = 0; i <= 30; ++i) {
    path::TrajectoryPoint p;
    p.p = Vec3(0.8, -0.15 + 0.3 * i / 30.0, -1.45);
    p.a = a;
    p.n = Vec3::UnitY();
    p.o = a.cross(p.n);
    t.points.push_back(p);
  }
  return t;
}

ToolJointMotion path_motion(const path::Trajectory& traj, double speed) {
  const motion::SmoothPath sp = motion::smooth_path(traj);
  motion::TimingOptions timing;
  timing.speed = speed;
  ToolJointMotion m;
  m.timed = motion::time_path(sp, timing);
  m.joints = solve_joint_trajectory(paper_arm(), default_mount(), m.timed);
  return m;
}

// Distance of p from the segment [a, b], and the fraction along it.
double on_segment(const Vec3& p, const Vec3& a, const Vec3& b, double& f) {
  const Vec3 d = b - a;
  f = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + f * d - p).norm();
}

void check_motion(const ToolJointMotion& path, const ToolJointMotion& whole, double standoff, double speed) {
  const ArmModel& m = paper_arm();
  const Iso3 X_VB = default_mount();
  const motion::TimedSample& first = path.timed.samples.front();
  const motion::TimedSample& last = path.timed.samples.back();
  ASSERT_EQ(whole.timed.samples.size(), whole.joints.samples.size());
  const auto& js = whole.joints.samples;
  // Phases in order, each present.
  std::size_t k = 0;
  while (k < js.size() && js[k].phase == Phase::kApproach) ++k;
  const std::size_t path_begin = k;
  while (k < js.size() && js[k].phase == Phase::kPath) ++k;
  const std::size_t retreat_begin = k;
  while (k < js.size() && js[k].phase == Phase::kRetreat) ++k;
  ASSERT_EQ(k, js.size()) << "phases out of order";
  ASSERT_GT(path_begin, 2u);
  ASSERT_GT(retreat_begin - path_begin, 2u);
  ASSERT_GT(js.size() - retreat_begin, 2u);
  const double rate = path.timed.timing.rate;
  // The path starts on the controller's grid, with the path's own joints.
  EXPECT_NEAR(js[path_begin].t * rate, std::round(js[path_begin].t * rate), 1e-6);
  EXPECT_NEAR(js[retreat_begin].t * rate, std::round(js[retreat_begin].t * rate), 1e-6);
  for (std::size_t i = path_begin; i < retreat_begin; ++i) {
    const JointSample& p = path.joints.samples[i - path_begin];
    EXPECT_LT((js[i].q - p.q).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_NEAR(js[i].t - js[path_begin].t, p.t, 1e-9) << i;
  }
  // The approach on its line, a held, from the standoff (at rest) down; the retreat back out.
  double prev_f = 0.0;
  for (std::size_t i = 0; i < js.size(); ++i) {
    if (i > 0) {
      EXPECT_GT(js[i].t, js[i - 1].t) << i;
    }
    if (js[i].phase == Phase::kPath) continue;
    const bool approach = js[i].phase == Phase::kApproach;
    const motion::TimedSample& at = approach ? first : last;
    const Iso3 X = forward_kinematics(m, X_VB, js[i].q);
    const Vec3 far = at.p - standoff * at.a;
    double f = 0.0;
    EXPECT_LT(on_segment(X.translation(), far, at.p, f), kPositionTol) << i;
    EXPECT_LT(std::acos(std::clamp(X.linear().col(2).dot(at.a), -1.0, 1.0)), kAngleTol) << i;
    if (i == 0 || i + 1 == js.size()) {
      EXPECT_LT(f, 1e-6) << i;  // starts and ends at the standoff
    }
    if (i == retreat_begin) {
      EXPECT_GT(f, 1.0 - 1e-6);  // the retreat starts at the last point
    }
    if (i > 0 && js[i].phase == js[i - 1].phase) {
      // Down the line on the approach, out on the retreat, never faster than the speed.
      EXPECT_TRUE(approach ? f >= prev_f - 1e-9 : f <= prev_f + 1e-9) << i;
      const Vec3 p0 = forward_kinematics(m, X_VB, js[i - 1].q).translation();
      // The chord within the speed, give or take the two samples' FK errors (1 % for the
      // chord of a curve in time: the speed profile's own rounding).
      const double slack = (js[i].position_error + js[i - 1].position_error) / (js[i].t - js[i - 1].t);
      EXPECT_LE((X.translation() - p0).norm() / (js[i].t - js[i - 1].t), speed * 1.01 + slack) << i;
    }
    prev_f = f;
  }
  // At rest at both ends (one-sided differences of a motion starting as t²: ~0).
  EXPECT_LT(js.front().qd.norm(), 1e-4);
  EXPECT_LT(js.back().qd.norm(), 1e-4);
  const auto issue = find_violation(m, whole.joints);
  EXPECT_FALSE(issue) << issue->message();
}

TEST(ApproachTest, ComesDownAlongTheApproachAxisAndBacksOffTheSameWay) {
  const ToolJointMotion path = path_motion(tilted_pass(), 0.05);
  ASSERT_FALSE(find_violation(paper_arm(), path.joints));
  ApproachOptions o;
  o.standoff = 0.05;
  const ToolJointMotion whole = with_approach_and_retreat(paper_arm(), default_mount(), path, o, false);
  check_motion(path, whole, 0.05, 0.05);
  // Rest to rest at 0.1 m/s² over 5 cm with 5 cm/s cruise: a trapezoid of 1.5 s at least.
  std::size_t first_path = 0;
  while (whole.joints.samples[first_path].phase == Phase::kApproach) ++first_path;
  EXPECT_GE(whole.joints.samples[first_path].t, 1.5 - 1e-6);
  EXPECT_LE(whole.joints.samples[first_path].t, 1.5 + 2.0 / path.timed.timing.rate);
}

// A jerk-limited path keeps its limit on the way to it and back: the whole motion's tool
// positions, by third differences at the rate (|Δ³p|/h³ is p⃛ averaged over 3h), within J
// to the 2 % of motion::time_path's own samples; the approach is the tangential S-curve,
// 2A/J longer than the trapezoid (1.5 s here).
TEST(ApproachTest, AJerkLimitedPathKeepsItsLimitOnTheApproach) {
  const motion::SmoothPath sp = motion::smooth_path(tilted_pass());
  motion::TimingOptions timing;
  timing.speed = 0.05;
  timing.jerk = 0.5;
  ToolJointMotion path;
  path.timed = motion::time_path(sp, timing);
  path.joints = solve_joint_trajectory(paper_arm(), default_mount(), path.timed);
  ApproachOptions o;
  o.standoff = 0.05;
  const ToolJointMotion whole = with_approach_and_retreat(paper_arm(), default_mount(), path, o, false);
  check_motion(path, whole, 0.05, 0.05);
  const auto& x = whole.timed.samples;
  const double h = 1.0 / timing.rate;
  double worst = 0.0;
  for (std::size_t i = 3; i < x.size(); ++i) {
    if (std::abs(x[i].t - x[i - 3].t - 3.0 * h) > 1e-9) continue;  // uniform steps only
    worst = std::max(worst, (x[i].p - 3.0 * x[i - 1].p + 3.0 * x[i - 2].p - x[i - 3].p).norm() / (h * h * h));
  }
  EXPECT_LE(worst, timing.jerk * 1.02);
  EXPECT_GT(worst, 0.45 * timing.jerk);
  std::size_t first_path = 0;
  while (whole.joints.samples[first_path].phase == Phase::kApproach) ++first_path;
  EXPECT_GE(whole.joints.samples[first_path].t, 1.5 + 2.0 * timing.accel / timing.jerk - 1e-6);
}

TEST(ApproachTest, TimeOptimalApproachAtItsOwnSpeed) {
  const ToolJointMotion path = path_motion(tilted_pass(), 0.05);
  ApproachOptions o;
  o.standoff = 0.08;
  o.speed = 0.02;
  const ToolJointMotion whole = with_approach_and_retreat(paper_arm(), default_mount(), path, o, true);
  check_motion(path, whole, 0.08, 0.02);
  // At most 2 cm/s over 8 cm: 4 s at least each way.
  std::size_t first_path = 0;
  while (whole.joints.samples[first_path].phase == Phase::kApproach) ++first_path;
  EXPECT_GE(whole.joints.samples[first_path].t, 4.0);
  EXPECT_GE(whole.timed.duration() - path.timed.duration(), 8.0);
}

TEST(ApproachTest, NoStandoffIsThePathAndBadOptionsAreInputErrors) {
  const ToolJointMotion path = path_motion(tilted_pass(), 0.05);
  ApproachOptions none;
  none.standoff = 0.0;
  const ToolJointMotion same = with_approach_and_retreat(paper_arm(), default_mount(), path, none, false);
  EXPECT_EQ(same.joints.samples.size(), path.joints.samples.size());
  for (const ApproachOptions bad : {ApproachOptions{-0.01, 0.0}, ApproachOptions{NAN, 0.0}, ApproachOptions{0.0005, 0.0},
                                    ApproachOptions{0.05, 0.06}, ApproachOptions{0.05, -1.0}})
    EXPECT_THROW(with_approach_and_retreat(paper_arm(), default_mount(), path, bad, false), InputError);
}

}  // namespace
}  // namespace aimpath::arm
