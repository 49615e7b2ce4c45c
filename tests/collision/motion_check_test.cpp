#include "aimpath/collision/motion_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aimpath/core/error.hpp"
#include "test_arms.hpp"

namespace aimpath::collision {
namespace {

using test::one_joint_arm;
using test::plane_mesh;

std::vector<arm::JointSample> sweep(double q0, double q1, double rate, double speed) {
  std::vector<arm::JointSample> out;
  const int n = static_cast<int>(std::round(std::abs(q1 - q0) / speed * rate));
  for (int k = 0; k <= n; ++k) {
    arm::JointSample s;
    s.t = k / rate;
    s.q = Eigen::VectorXd::Constant(1, q0 + (q1 - q0) * k / n);
    out.push_back(s);
  }
  return out;
}

TEST(MotionCheck, FirstHitIsTheSampleWhereTheLinkCrossesTheMargin) {
  // The sphere of the checker test: clearance 0.25 − 0.4 sin q, swept at 0.1 rad/s, 100 Hz.
  const arm::ArmModel arm = one_joint_arm(R"(<collision><origin xyz="0.4 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>)");
  Obstacles o;
  o.surface = std::make_shared<TriangleMesh>(plane_mesh(-0.3));
  const Checker checker(arm, Iso3::Identity(), o);
  const auto samples = sweep(0.0, 1.0, 100.0, 0.1);
  const Phase phase = Phase::kApproach;
  const MotionCheck check = check_motion(checker, samples, std::span<const Phase>(&phase, 1));
  ASSERT_FALSE(check.collision_free());
  // The first sample with 0.25 − 0.4 sin q < 0.02.
  std::size_t expected = 0;
  while (0.25 - 0.4 * std::sin(samples[expected].q[0]) >= 0.02) ++expected;
  EXPECT_EQ(check.first_hit->sample, expected);
  EXPECT_EQ(check.first_hit->fraction, 0.0);
  EXPECT_NEAR(check.first_hit->t, samples[expected].t, 1e-12);
  const std::string why = check.message();
  std::ostringstream t;
  t.precision(3);
  t << std::fixed << samples[expected].t;
  EXPECT_NE(why.find("collision in the approach phase at sample " + std::to_string(expected) + " of 1001 (t = " +
                     t.str() + " s): link 'arm' is"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find(" mm from the surface (clearance 20.0 mm)"), std::string::npos) << why;
  // Into the plane on the way: the smallest clearance is 0.
  EXPECT_EQ(check.closest->clearance.distance, 0.0);
}

TEST(MotionCheck, AStepBetweenTwoClearSamplesThatPassesThroughTheHullIsFound) {
  // A sphere swinging about z from q = −1 to 1 in one step, past a box at q = 0.
  const arm::ArmModel arm = one_joint_arm(R"(<collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>)",
                                          "0 0 1");
  Obstacles o;
  Box box;
  box.size = Vec3(0.1, 0.1, 0.1);
  box.X_VH.translation() = Vec3(0.5, 0, 0);
  o.hull_box = box;
  const Checker checker(arm, Iso3::Identity(), o);
  std::vector<arm::JointSample> samples(2);
  samples[0].q = Eigen::VectorXd::Constant(1, -1.0);
  samples[1].q = Eigen::VectorXd::Constant(1, 1.0);
  samples[1].t = 2.0;
  EXPECT_FALSE(checker.query(samples[0].q, Phase::kTransit).collision);
  EXPECT_FALSE(checker.query(samples[1].q, Phase::kTransit).collision);
  const Phase phase = Phase::kTransit;
  const MotionCheck check = check_motion(checker, samples, std::span<const Phase>(&phase, 1));
  ASSERT_FALSE(check.collision_free());
  EXPECT_EQ(check.first_hit->sample, 0u);
  EXPECT_GT(check.first_hit->fraction, 0.0);
  EXPECT_LT(check.first_hit->fraction, 0.5);
  EXPECT_NE(check.message().find("between samples 0 and 1 of 2"), std::string::npos) << check.message();
  EXPECT_NE(check.message().find("the hull"), std::string::npos) << check.message();
  // Steps of at most 5 mm on a 0.55 m radius over 2 rad: about 220 states.
  EXPECT_GE(check.states, 2 + 2 * 0.55 / 0.005 - 2);
  // At q = 0 the sphere is inside the box.
  EXPECT_EQ(check.closest->clearance.distance, 0.0);
}

TEST(MotionCheck, SmallestClearanceEqualsTheBruteForceMinimumOverEverySample) {
  // The paper's arm under its hull above a plane, a wandering motion of 3000 samples:
  // the skipping check's smallest clearance equals the minimum of a query at every sample.
  Obstacles o;
  o.hull_box = paper_hull();
  o.surface = std::make_shared<TriangleMesh>(plane_mesh(-1.5));
  o.clearance = 0.01;
  const Checker checker(arm::paper_arm(), arm::default_mount(), o);
  std::vector<arm::JointSample> samples;
  std::vector<Phase> phases;
  for (int k = 0; k < 3000; ++k) {
    const double t = k / 100.0;
    arm::JointSample s;
    s.t = t;
    s.q.resize(5);
    s.q << 0.4 * std::sin(0.3 * t), -0.9 + 0.5 * std::sin(0.21 * t), 1.6 + 0.4 * std::cos(0.17 * t),
        0.3 * std::sin(0.5 * t), 0.8 + 0.6 * std::sin(0.4 * t);
    samples.push_back(s);
    phases.push_back(k < 1000 ? Phase::kTransit : Phase::kPath);
  }
  const MotionCheck check = check_motion(checker, samples, phases);
  double brute = 1e300, brute_self = 1e300;
  std::size_t at = 0, at_self = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double d = checker.query(samples[i].q, phases[i], Pairs::kObstacles).distance;
    if (d < brute) {
      brute = d;
      at = i;
    }
    const double d_self = checker.query(samples[i].q, phases[i], Pairs::kSelf).distance;
    if (d_self < brute_self) {
      brute_self = d_self;
      at_self = i;
    }
  }
  ASSERT_TRUE(check.closest);
  EXPECT_EQ(check.closest->clearance.distance, brute);
  EXPECT_EQ(check.closest->sample, at);
  ASSERT_TRUE(check.closest_self);
  EXPECT_EQ(check.closest_self->clearance.distance, brute_self);
  EXPECT_EQ(check.closest_self->sample, at_self);
  EXPECT_EQ(check.collision_free(), brute >= 0.01 && brute_self >= checker.self_clearance_margin());
  // Most queries skipped: 7 shapes × 2 obstacles and 8 pairs of link shapes a state.
  EXPECT_LT(check.queries, samples.size() * (7 * 2 + 8) / 4);
  EXPECT_NE(check.summary().find("clearance: smallest"), std::string::npos);
}

TEST(MotionCheck, RefusesMismatchedPhasesAndBadSamples) {
  const Checker checker(arm::paper_arm(), arm::default_mount(), Obstacles{});
  std::vector<arm::JointSample> samples(3);
  for (auto& s : samples) s.q = Eigen::VectorXd::Zero(5);
  std::vector<Phase> two(2, Phase::kPath);
  EXPECT_THROW(check_motion(checker, samples, two), InputError);
  samples[1].q = Eigen::VectorXd::Zero(4);
  std::vector<Phase> one(1, Phase::kPath);
  EXPECT_THROW(check_motion(checker, samples, one), InputError);
  samples[1].q = Eigen::VectorXd::Zero(5);
  samples[1].q[2] = NAN;
  EXPECT_THROW(check_motion(checker, samples, one), InputError);
  samples[1].q[2] = 0;
  MotionCheckOptions bad;
  bad.max_step = 0;
  EXPECT_THROW(check_motion(checker, samples, one, bad), InputError);
  // No obstacles: only the links against each other, apart when stretched out.
  const MotionCheck free = check_motion(checker, samples, one);
  EXPECT_TRUE(free.collision_free());
  EXPECT_FALSE(free.closest);
  EXPECT_TRUE(free.closest_self);
}

}  // namespace
}  // namespace aimpath::collision
