// The arm as the view draws it, against analytic kinematics: a planar two-link arm's elbow
// and tool where trigonometry puts them, the skeleton's tool point is forward kinematics',
// its links keep their lengths in every pose; the planned pose along the joint trajectory by
// linear interpolation; the current pose from the controller's progress only for the motion
// the console uploaded.
#include "aimpath/gui/arm_pose.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aimpath/arm/kinematics.hpp"

namespace aimpath::gui {
namespace {

constexpr double kExact = 1e-12;  // a few rotations of unit-size values

// Two revolute joints about z, links of 0.5 m and 0.3 m along x, the tool 0.1 m further.
const char* kPlanarUrdf = R"(<robot name="planar">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tool"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
  <joint name="tip" type="fixed"><parent link="fore"/><child link="tool"/><origin xyz="0.4 0 0"/></joint>
</robot>)";

TEST(ArmPose, APlanarArmsJointsAreWhereTrigonometryPutsThem) {
  const arm::ArmModel model = arm::parse_urdf(kPlanarUrdf, "planar.urdf");
  ASSERT_EQ(model.dof(), 2u);
  const Iso3 X_VB = arm::mount_pose(1.0, 2.0, 3.0, 0, 0, 0);
  const double q1 = 0.7, q2 = -1.1;
  const ArmSkeleton s = arm_skeleton(model, X_VB, Eigen::Vector2d(q1, q2));
  ASSERT_EQ(s.points_V.size(), 4u);  // base, shoulder, elbow, tool
  const Vec3 base(1.0, 2.0, 3.0), shoulder = base + Vec3(0, 0, 0.2);
  const Vec3 elbow = shoulder + 0.5 * Vec3(std::cos(q1), std::sin(q1), 0);
  const Vec3 tool = elbow + 0.4 * Vec3(std::cos(q1 + q2), std::sin(q1 + q2), 0);
  EXPECT_LT((s.points_V[0] - base).norm(), kExact);
  EXPECT_LT((s.points_V[1] - shoulder).norm(), kExact);
  EXPECT_LT((s.points_V[2] - elbow).norm(), kExact);
  EXPECT_LT((s.points_V[3] - tool).norm(), kExact);
  EXPECT_LT((s.X_VT.linear().col(0) - Vec3(std::cos(q1 + q2), std::sin(q1 + q2), 0)).norm(), kExact);
}

TEST(ArmPose, ThePaperArmsToolIsForwardKinematicsAndItsLinksAreRigid) {
  const arm::ArmModel& model = arm::paper_arm();
  const Iso3 X_VB = arm::default_mount();
  const ArmSkeleton home = arm_skeleton(model, X_VB, arm::home(model));
  ASSERT_EQ(home.points_V.size(), model.dof() + 2);
  std::mt19937 rng(7);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd q(model.dof());
    for (std::size_t i = 0; i < model.dof(); ++i)
      q[i] = std::uniform_real_distribution<double>(model.joints[i].lower, model.joints[i].upper)(rng);
    const ArmSkeleton s = arm_skeleton(model, X_VB, q);
    const Iso3 fk = arm::forward_kinematics(model, X_VB, q);
    EXPECT_LT((s.points_V.back() - fk.translation()).norm(), kExact);
    EXPECT_LT((s.X_VT.matrix() - fk.matrix()).norm(), kExact);
    EXPECT_LT((s.points_V.front() - X_VB.translation()).norm(), kExact);
    for (std::size_t i = 0; i + 1 < s.points_V.size(); ++i)  // revolute joints only: rigid links
      EXPECT_NEAR((s.points_V[i + 1] - s.points_V[i]).norm(), (home.points_V[i + 1] - home.points_V[i]).norm(), 1e-9);
  }
}

arm::JointTrajectory ramp() {
  arm::JointTrajectory t;
  for (int k = 0; k <= 4; ++k) {
    arm::JointSample s;
    s.t = 0.5 * k;
    s.q = Eigen::Vector2d(0.1 * k, -0.2 * k * k);
    t.samples.push_back(s);
  }
  return t;
}

TEST(ArmPose, ThePlannedPoseIsInterpolatedAlongTheJointTrajectory) {
  const arm::JointTrajectory t = ramp();
  EXPECT_FALSE(joints_at(arm::JointTrajectory{}, 0.0));
  EXPECT_LT((*joints_at(t, 0.75) - Eigen::Vector2d(0.15, -0.5)).norm(), kExact);  // between 1 and 2
  EXPECT_LT((*joints_at(t, 1.0) - Eigen::Vector2d(0.2, -0.8)).norm(), kExact);    // on sample 2
  EXPECT_LT((*joints_at(t, -3.0) - t.samples.front().q).norm(), kExact);   // before: the first
  EXPECT_LT((*joints_at(t, 9.0) - t.samples.back().q).norm(), kExact);     // after: the last
  EXPECT_LT((*joints_at(t, std::nan("")) - t.samples.front().q).norm(), kExact);
}

TEST(ArmPose, TheCurrentPoseFollowsTheControllersProgressOnlyForTheUploadedMotion) {
  const arm::JointTrajectory t = ramp();
  link::StatusPayload status;
  status.document_crc = 0xC0FFEE;
  status.progress = 0.375;  // 0.75 s of 2 s
  const auto q = current_joints(t, 0xC0FFEE, status);
  ASSERT_TRUE(q);
  EXPECT_LT((*q - Eigen::Vector2d(0.15, -0.5)).norm(), kExact);
  EXPECT_FALSE(current_joints(t, 0xBEEF, status));         // another document
  EXPECT_FALSE(current_joints(t, 0xC0FFEE, std::nullopt));  // no status yet
  EXPECT_FALSE(current_joints(t, 0, status));               // nothing uploaded
  status.progress = 7.0;                                     // out of range: the end
  EXPECT_LT((*current_joints(t, 0xC0FFEE, status) - t.samples.back().q).norm(), kExact);
}

}  // namespace
}  // namespace aimpath::gui
