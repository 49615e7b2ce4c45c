#include "aimpath/collision/transit.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "aimpath/arm/validation.hpp"
#include "aimpath/core/error.hpp"
#include "test_arms.hpp"

namespace aimpath::collision {
namespace {

using test::planar_arm;
using test::plane_mesh;

// The planar arm reaching from one side of a post to the other: the straight joint-space
// line swings link 2 through the post.
struct PostScene {
  arm::ArmModel arm = planar_arm();
  Obstacles obstacles;
  Eigen::VectorXd from{2}, to{2};
  PostScene() {
    Box post;
    post.size = Vec3(0.1, 0.1, 1.0);
    post.X_VH.translation() = Vec3(0.85, 0.0, 0.0);
    obstacles.hull_box = post;
    from << -0.6, 0.3;
    to << 0.6, -0.3;
  }
};

// Dense re-check: every sample and states between them no point of a link moves more than
// 1 mm apart, each queried exactly (no skipping): the smallest distance of the kind of pairs.
double dense_min_clearance(const Checker& checker, const std::vector<arm::JointSample>& samples,
                           Pairs pairs = Pairs::kObstacles) {
  double min = 1e300;
  for (std::size_t i = 0; i + 1 < samples.size(); ++i) {
    const double bound = checker.motion_bound(samples[i].q, samples[i + 1].q);
    const int k = std::max(1, static_cast<int>(std::ceil(bound / 0.001)));
    for (int j = 0; j < k; ++j) {
      const double f = static_cast<double>(j) / k;
      min = std::min(min, checker.query((1 - f) * samples[i].q + f * samples[i + 1].q, Phase::kTransit, pairs).distance);
    }
  }
  return std::min(min, checker.query(samples.back().q, Phase::kTransit, pairs).distance);
}

TEST(Transit, AroundAPostBetweenStartAndGoalIsCollisionFreeWhenDenselyRechecked) {
  const PostScene scene;
  const Checker checker(scene.arm, Iso3::Identity(), scene.obstacles);
  // The straight line collides.
  std::vector<arm::JointSample> line(2);
  line[0].q = scene.from;
  line[1].q = scene.to;
  line[1].t = 1;
  const Phase phase = Phase::kTransit;
  ASSERT_FALSE(check_motion(checker, line, std::span<const Phase>(&phase, 1)).collision_free());

  const Transit transit = plan_transit(checker, scene.from, scene.to);
  EXPECT_FALSE(transit.direct);
  EXPECT_GE(transit.waypoints.size(), 3u);
  ASSERT_GE(transit.samples.size(), 2u);
  EXPECT_EQ(transit.samples.front().q, scene.from);
  EXPECT_EQ(transit.samples.back().q, scene.to);
  EXPECT_NEAR(transit.samples.back().t, transit.duration, 1e-9);
  // The re-check allows 1 mm of motion between states: the clearance there is at least
  // the margin less 1 mm (the planner's own states were at most 5 mm apart).
  EXPECT_GE(dense_min_clearance(checker, transit.samples), checker.clearance_margin() - 0.005);
  EXPECT_TRUE(transit.check.collision_free());
  // Within the joint limits, by the finite differences validation uses.
  arm::JointTrajectory jt;
  jt.joint_names = scene.arm.joint_names();
  jt.samples = transit.samples;
  EXPECT_FALSE(arm::find_violation(scene.arm, jt));
  EXPECT_LE(arm::limit_ratio(scene.arm, jt), 1.0);
  // Rest at both ends.
  EXPECT_LT(transit.samples.front().qd.norm(), 1e-9);
  EXPECT_LT(transit.samples.back().qd.norm(), 0.05);
}

TEST(Transit, TheSameSeedGivesTheSameTransit) {
  const PostScene scene;
  const Checker checker(scene.arm, Iso3::Identity(), scene.obstacles);
  const Transit a = plan_transit(checker, scene.from, scene.to);
  const Transit b = plan_transit(checker, scene.from, scene.to);
  ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
  for (std::size_t i = 0; i < a.waypoints.size(); ++i) EXPECT_EQ(a.waypoints[i], b.waypoints[i]);
  EXPECT_EQ(a.duration, b.duration);
}

TEST(Transit, AFreeStraightLineIsTakenDirectly) {
  const PostScene scene;
  const Checker checker(scene.arm, Iso3::Identity(), scene.obstacles);
  Eigen::VectorXd to(2);
  to << -0.2, 0.1;
  const Transit t = plan_transit(checker, scene.from, to);
  EXPECT_TRUE(t.direct);
  EXPECT_EQ(t.waypoints.size(), 2u);
  // One synchronised profile: joint 1 moves 0.4 rad within 0.95 rad/s, 1.9 rad/s² (the
  // limits at 95 %, acceleration = velocity / 0.5 s): too short to reach 0.95 rad/s, a
  // triangle of 2·sqrt(0.4 / 1.9) s.
  EXPECT_NEAR(t.duration, 2.0 * std::sqrt(0.4 / 1.9), 1e-9);
  // A longer one reaches the velocity limit: a trapezoid of 1.2 / 0.95 + 0.5 s.
  Eigen::VectorXd far(2);
  far << 0.6, 0.3;
  Eigen::VectorXd near(2);
  near << -0.6, 0.3;
  Obstacles none;
  const Checker free(scene.arm, Iso3::Identity(), none);
  EXPECT_NEAR(plan_transit(free, near, far).duration, 1.2 / 0.95 + 0.5, 1e-9);
}

TEST(Transit, PaperArmFromStowToAWorkPoseAboveTheBottom) {
  Obstacles o;
  o.hull_box = paper_hull();
  o.surface = std::make_shared<TriangleMesh>(plane_mesh(-1.5));
  const Checker checker(arm::paper_arm(), arm::default_mount(), o);
  const Eigen::VectorXd stow = paper_arm_stow();
  const Clearance at_stow = checker.query(stow, Phase::kTransit);
  EXPECT_FALSE(at_stow.collision) << at_stow.link << " " << at_stow.obstacle << " " << at_stow.distance;
  Eigen::VectorXd work(5);
  work << 0.3, -0.9, 1.4, 0.0, 1.0;
  ASSERT_FALSE(checker.query(work, Phase::kTransit).collision);
  const Transit t = plan_transit(checker, stow, work);
  EXPECT_GE(dense_min_clearance(checker, t.samples), checker.clearance_margin() - 0.005);
  // The links keep their own margin from each other all the way (folded at the stow pose,
  // the forearm under the upper arm).
  EXPECT_GE(dense_min_clearance(checker, t.samples, Pairs::kSelf), checker.self_clearance_margin() - 0.005);
  arm::JointTrajectory jt;
  jt.joint_names = arm::paper_arm().joint_names();
  jt.samples = t.samples;
  EXPECT_FALSE(arm::find_violation(arm::paper_arm(), jt));
}

TEST(Transit, RefusesAStartInCollisionNamingTheLinkAndBadInput) {
  const PostScene scene;
  const Checker checker(scene.arm, Iso3::Identity(), scene.obstacles);
  Eigen::VectorXd in_post(2);
  in_post << 0.0, 0.0;  // link 2 through the post at x = 0.85
  try {
    plan_transit(checker, in_post, scene.to);
    ADD_FAILURE() << "no error";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("transit: the start is not clear: link 'l2' touches or enters the hull"),
              std::string::npos)
        << e.what();
  }
  Eigen::VectorXd outside(2);
  outside << 3.5, 0.0;
  EXPECT_THROW(plan_transit(checker, outside, scene.to), InputError);
  EXPECT_THROW(plan_transit(checker, Eigen::VectorXd::Zero(3), scene.to), InputError);
  TransitOptions bad;
  bad.rate = 0;
  EXPECT_THROW(plan_transit(checker, scene.from, scene.to, bad), InputError);
}

}  // namespace
}  // namespace aimpath::collision
