#include "aimpath/collision/checker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"
#include "test_arms.hpp"

namespace aimpath::collision {
namespace {

using test::one_joint_arm;
using test::plane_mesh;

// FCL's GJK stops within 1e-6 m of the distance (DistanceRequest::distance_tolerance); the
// shapes are exact (spheres, boxes, cylinders), so that is the error.
constexpr double kGjkTol = 1e-5;
// Against the surface the distance is closed-form (segment to triangle): rounding only.
constexpr double kExact = 1e-12;

Eigen::VectorXd q1(double v) { return Eigen::VectorXd::Constant(1, v); }

TEST(CollisionShapes, UrdfCollisionShapesFollowTheirBodies) {
  const arm::ArmModel& paper = arm::paper_arm();
  ASSERT_EQ(paper.collision.size(), 7u);
  // link1 on the waist's body (0), link2 on the shoulder's (1), ..., tool0 folded onto link4's body (4).
  EXPECT_EQ(paper.collision[0].link, "link1");
  EXPECT_EQ(paper.collision[0].body, 0);
  EXPECT_EQ(paper.collision[0].type, arm::CollisionShape::Type::kCylinder);
  EXPECT_NEAR(paper.collision[0].size.x(), 0.06, 1e-12);
  EXPECT_EQ(paper.collision[1].link, "link2");
  EXPECT_EQ(paper.collision[1].body, 1);
  EXPECT_EQ(paper.collision[2].type, arm::CollisionShape::Type::kSphere);
  const arm::CollisionShape& tip = paper.collision.back();
  EXPECT_EQ(tip.link, "tool0");
  EXPECT_EQ(tip.body, 4);
  EXPECT_TRUE(tip.tool);
  EXPECT_FALSE(paper.collision[5].tool);
  // tool0's cylinder centre 0.03 m behind the tool point, along the approach axis: in link4's
  // frame the tool point is at x = 0.1, the approach along +x.
  EXPECT_LT((tip.X_FS.translation() - Vec3(0.07, 0, 0)).norm(), 1e-12);
  EXPECT_LT((tip.X_FS.linear().col(2) - Vec3::UnitX()).norm(), 1e-12);

  EXPECT_THROW(one_joint_arm(R"(<collision><geometry><sphere radius="-1"/></geometry></collision>)"), InputError);
  EXPECT_THROW(one_joint_arm(R"(<collision><geometry><mesh filename="package://x/y.stl"/></geometry></collision>)"),
               InputError);
}

TEST(Checker, SphereLinkCrossingAPlaneAtAKnownAngle) {
  // A sphere r = 0.05 at x = 0.4 on a joint about y: centre (0.4 cos q, 0, −0.4 sin q); a
  // plane at z = −0.3: clearance 0.3 − 0.4 sin q − 0.05.
  const arm::ArmModel arm = one_joint_arm(R"(<collision><origin xyz="0.4 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>)");
  Obstacles o;
  o.surface = std::make_shared<TriangleMesh>(plane_mesh(-0.3));
  o.clearance = 0.02;
  const Checker checker(arm, Iso3::Identity(), o);
  for (double q = 0.0; q < 0.5; q += 0.05) {
    const Clearance c = checker.query(q1(q), Phase::kTransit);
    EXPECT_NEAR(c.distance, 0.3 - 0.4 * std::sin(q) - 0.05, kExact) << q;
    EXPECT_EQ(c.link, "arm");
    EXPECT_EQ(c.obstacle, "surface");
  }
  // The margin is crossed where 0.25 − 0.4 sin q = 0.02.
  const double q_star = std::asin(0.23 / 0.4);
  EXPECT_FALSE(checker.query(q1(q_star - 1e-3), Phase::kTransit).collision);
  EXPECT_TRUE(checker.query(q1(q_star + 1e-3), Phase::kTransit).collision);
  // Into the plane: touching or entering counts as 0.
  EXPECT_EQ(checker.query(q1(0.7), Phase::kTransit).distance, 0.0);
  // A mesh is a surface, not a half-space: a link wholly beyond it is at a distance again
  // (the motion check catches the crossing on the way there).
  EXPECT_NEAR(checker.query(q1(1.2), Phase::kTransit).distance, 0.4 * std::sin(1.2) - 0.3 - 0.05, kGjkTol);
}

TEST(Checker, CylinderLinkIsExactAgainstTheHullAndTheSurface) {
  // A cylinder r = 0.04 from x = 0 to 0.4. Against a hull whose top is the plane z = −0.5,
  // and against a surface at z = −0.5: its lowest point, the far rim, at
  // z = −0.4 sin q − 0.04 cos q for q in (0, π/2) — not the capsule's −0.4 sin q − 0.04,
  // which reaches r beyond the end face.
  const arm::ArmModel arm = one_joint_arm(
      R"(<collision><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision>)");
  Obstacles hull;
  hull.hull_box = Box{Vec3(4, 4, 1), Iso3::Identity()};
  hull.hull_box->X_VH.translation() = Vec3(0, 0, -1.0);
  Obstacles surface;
  surface.surface = std::make_shared<TriangleMesh>(plane_mesh(-0.5));
  const Checker by_hull(arm, Iso3::Identity(), hull), by_surface(arm, Iso3::Identity(), surface);
  for (double q = 0.1; q < 1.5; q += 0.2) {
    const double rim = 0.5 - 0.4 * std::sin(q) - 0.04 * std::cos(q);
    EXPECT_NEAR(by_hull.query(q1(q), Phase::kTransit).distance, rim, kGjkTol) << q;
    EXPECT_NEAR(by_surface.query(q1(q), Phase::kTransit).distance, rim, kGjkTol) << q;
  }
  // Pointing straight down (q = π/2) the end face is flat on: 0.5 − 0.4 = 0.1 m, where the
  // capsule would say 0.06 m.
  EXPECT_NEAR(by_surface.query(q1(M_PI / 2), Phase::kTransit).distance, 0.1, kGjkTol);
}

TEST(Checker, ShortWideCylinderAndBoxAboveABumpAreExact) {
  // The paper's wrist: a cylinder r = 0.03, 0.04 long, its axis vertical, its lower end
  // face 0.05 m above a plane with a bump (a tent of two triangles) whose ridge rises to
  // 0.02 m under the face's edge: the distance is from the ridge to the face, 0.03 m, where
  // its capsule would reach 0.03 m lower and touch. Then a box 0.06 × 0.06 × 0.04 in its
  // place: its bottom face is as far.
  const std::string cyl = R"(<collision><origin xyz="0.5 0 -0.07"/><geometry><cylinder radius="0.03" length="0.04"/></geometry></collision>)";
  const std::string box = R"(<collision><origin xyz="0.5 0 -0.07"/><geometry><box size="0.06 0.06 0.04"/></geometry></collision>)";
  TriangleMesh bump;
  // Ground at z = −0.14, ridge along y at x = 0.52, z = −0.12 (0.05 below the face at −0.09 … less 0.02).
  bump.vertices = {Vec3(0.40, -1, -0.14), Vec3(0.52, -1, -0.12), Vec3(0.64, -1, -0.14),
                   Vec3(0.40, 1, -0.14),  Vec3(0.52, 1, -0.12),  Vec3(0.64, 1, -0.14)};
  bump.faces = {Face{0, 1, 4}, Face{0, 4, 3}, Face{1, 2, 5}, Face{1, 5, 4}};
  Obstacles o;
  o.surface = std::make_shared<TriangleMesh>(bump);
  o.clearance = 0.02;
  for (const std::string& shape : {cyl, box}) {
    const Checker checker(one_joint_arm(shape), Iso3::Identity(), o);
    const Clearance c = checker.query(q1(0.0), Phase::kTransit);
    // The face at z = −0.09; the ridge at −0.12: 0.03 m, within the face's footprint.
    EXPECT_NEAR(c.distance, 0.03, kGjkTol) << shape;
    EXPECT_FALSE(c.collision) << shape;
    // Lowered by 0.015 m (a prismatic-free way: a mount 0.015 m lower), 0.015 m: under the margin.
    Iso3 lower = Iso3::Identity();
    lower.translation() = Vec3(0, 0, -0.015);
    const Checker low(one_joint_arm(shape), lower, o);
    EXPECT_NEAR(low.query(q1(0.0), Phase::kTransit).distance, 0.015, kGjkTol) << shape;
    EXPECT_TRUE(low.query(q1(0.0), Phase::kTransit).collision) << shape;
  }
}

TEST(Checker, HullCornerIsTheNearestFeature) {
  // A unit box at the origin; the arm mounted beyond its (+,+,+) corner, a sphere r = 0.05
  // swinging about z at 0.2 m: the corner (0.5, 0.5, 0.5) is the nearest point for q in [0, π/2].
  const arm::ArmModel arm = one_joint_arm(R"(<collision><origin xyz="0.2 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>)",
                                          "0 0 1");
  Obstacles o;
  o.hull_box = Box{Vec3(1, 1, 1), Iso3::Identity()};
  Iso3 X_VB = Iso3::Identity();
  X_VB.translation() = Vec3(0.8, 0.8, 0.8);
  const Checker checker(arm, X_VB, o);
  for (double q = 0.0; q <= M_PI / 2; q += M_PI / 10) {
    const Vec3 c(0.8 + 0.2 * std::cos(q), 0.8 + 0.2 * std::sin(q), 0.8);
    const Clearance got = checker.query(q1(q), Phase::kPath);
    EXPECT_NEAR(got.distance, (c - Vec3(0.5, 0.5, 0.5)).norm() - 0.05, kGjkTol) << q;
    EXPECT_EQ(got.obstacle, "hull");
  }
  // Mounted beside the face x = 0.5 and swung towards it: the face is nearest.
  X_VB.translation() = Vec3(0.8, 0.0, 0.0);
  const Checker beside(arm, X_VB, o);
  EXPECT_NEAR(beside.query(q1(M_PI), Phase::kPath).distance, 0.6 - 0.5 - 0.05, kGjkTol);
  EXPECT_NEAR(beside.query(q1(M_PI / 2), Phase::kPath).distance, 0.8 - 0.5 - 0.05, kGjkTol);
}

TEST(Checker, BaseShapesAreNotCheckedAgainstTheHullAndTheToolMayTouchTheSurfaceWhileWorking) {
  const std::string xml = R"(<robot name="two"><link name="base"><collision><geometry><sphere radius="0.3"/></geometry></collision></link>
    <link name="arm"/><link name="tip"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
    <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
    <joint name="t" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/></joint></robot>)";
  const arm::ArmModel arm = arm::parse_urdf(xml, "two.urdf");
  ASSERT_EQ(arm.collision.size(), 2u);
  EXPECT_EQ(arm.collision[0].body, -1);
  EXPECT_TRUE(arm.collision[1].tool);
  Obstacles o;
  o.hull_box = Box{Vec3(0.2, 0.2, 0.2), Iso3::Identity()};  // inside the base sphere
  o.surface = std::make_shared<TriangleMesh>(plane_mesh(-0.53));  // the tip sphere 0.01 above it at q = π/2
  const Checker checker(arm, Iso3::Identity(), o);
  const Clearance working = checker.query(q1(M_PI / 2), Phase::kPath);
  // Path phase: the tip against the hull only (0.5 − 0.1 − 0.02 = 0.38 to the box's bottom);
  // the base sphere against the surface: 0.53 − 0.3.
  EXPECT_FALSE(working.collision);
  EXPECT_NEAR(working.distance, 0.23, kGjkTol);
  EXPECT_EQ(working.link, "base");
  const Clearance moving = checker.query(q1(M_PI / 2), Phase::kTransit);
  EXPECT_TRUE(moving.collision);
  EXPECT_EQ(moving.link, "tip");
  EXPECT_NEAR(moving.distance, 0.01, kGjkTol);
}

TEST(Checker, PaperArmUnderThePaperHull) {
  // Stretched along x (q = 0) under the hull of Table 1: link 1's top and link 2's top are
  // both 0.05 m below the underside (z = −0.75).
  Obstacles o;
  o.hull_box = paper_hull();
  const Checker checker(arm::paper_arm(), arm::default_mount(), o);
  const Clearance zero = checker.query(Eigen::VectorXd::Zero(5), Phase::kTransit);
  EXPECT_NEAR(zero.distance, 0.05, kGjkTol);
  EXPECT_FALSE(zero.collision);
  // Shoulder up by θ: link 2 (r 0.05 along the line from the shoulder (0.3, −0.85) at θ
  // above horizontal) nears the bow's lower edge (x 0.6, z −0.75): 0.1 cos θ − 0.3 sin θ − 0.05.
  for (double theta : {0.05, 0.1, 0.15}) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(5);
    q[1] = theta;
    const Clearance c = checker.query(q, Phase::kTransit);
    const double expected = std::min(0.05, 0.1 * std::cos(theta) - 0.3 * std::sin(theta) - 0.05);
    EXPECT_NEAR(c.distance, std::max(0.0, expected), kGjkTol) << theta;
    EXPECT_EQ(c.collision, expected < 0.02) << theta;
  }
  Eigen::VectorXd up = Eigen::VectorXd::Zero(5);
  up[1] = 0.5236;  // the shoulder's upper limit: into the hull
  const Clearance hit = checker.query(up, Phase::kTransit);
  EXPECT_TRUE(hit.collision);
  EXPECT_EQ(hit.link, "link2");
  EXPECT_EQ(hit.obstacle, "hull");
}

TEST(Checker, MotionBoundHoldsForThePathOfTheToolPoint) {
  // The tool point is on the tool tip's shape: the length of its path along the straight
  // joint-space line (summed over fine steps) is within the bound.
  const Checker checker(arm::paper_arm(), arm::default_mount(), Obstacles{});
  Eigen::VectorXd a(5), b(5);
  a << 0.1, -1.0, 1.2, 0.3, -0.4;
  b << 0.6, -0.5, 0.2, 1.4, 0.9;
  double length = 0.0;
  Vec3 prev = arm::forward_kinematics(arm::paper_arm(), arm::default_mount(), a).translation();
  for (int i = 1; i <= 1000; ++i) {
    const double f = i / 1000.0;
    const Vec3 p = arm::forward_kinematics(arm::paper_arm(), arm::default_mount(), (1 - f) * a + f * b).translation();
    length += (p - prev).norm();
    prev = p;
  }
  EXPECT_GT(length, 0.1);
  EXPECT_LE(length, checker.motion_bound(a, b));
  EXPECT_EQ(checker.motion_bound(a, a), 0.0);
  // One joint alone: the waist moves the tool point, at most 1.25 m from its axis, by at
  // most 1.25 m per radian (link 1 + 2 + 3 + 4 lengths and the tool shapes' radii).
  Eigen::VectorXd w = a;
  w[0] += 0.1;
  EXPECT_LE(checker.motion_bound(a, w), 0.1 * (0.05 + 0.5 + 0.5 + 0.1 + 0.06 + 0.03));
}

TEST(Checker, RefusesBadOptions) {
  Obstacles o;
  o.clearance = -0.01;
  EXPECT_THROW(Checker(arm::paper_arm(), arm::default_mount(), o), InputError);
  o = Obstacles{};
  o.hull_box = Box{Vec3(1, 0, 1), Iso3::Identity()};
  EXPECT_THROW(Checker(arm::paper_arm(), arm::default_mount(), o), InputError);
  o = Obstacles{};
  o.surface = std::make_shared<TriangleMesh>();
  EXPECT_THROW(Checker(arm::paper_arm(), arm::default_mount(), o), InputError);
}

}  // namespace
}  // namespace aimpath::collision

#include "checker_impl.hpp"

namespace aimpath::collision {
namespace {

TEST(Checker, TheQuickClearTestAgreesWithTheQuery) {
  Obstacles o;
  o.hull_box = paper_hull();
  o.surface = std::make_shared<TriangleMesh>(test::plane_mesh(-1.5));
  const Checker checker(arm::paper_arm(), arm::default_mount(), o);
  std::mt19937 rng(5);
  int collisions = 0;
  for (int k = 0; k < 500; ++k) {
    Eigen::VectorXd q(5);
    for (int i = 0; i < 5; ++i) {
      const auto& j = arm::paper_arm().joints[static_cast<std::size_t>(i)];
      q[i] = std::uniform_real_distribution<double>(j.lower, j.upper)(rng);
    }
    const bool hit = checker.query(q, Phase::kTransit).collision;
    collisions += hit;
    EXPECT_EQ(checker.impl().clear(q, Phase::kTransit), !hit) << k;
  }
  EXPECT_GT(collisions, 10);
  EXPECT_LT(collisions, 490);
}

}  // namespace
}  // namespace aimpath::collision
