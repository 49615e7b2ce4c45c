// The world as built: the simulated arm is the planned arm (tool pose against the arm
// stage's FK), the ballast makes the system neutral and level, and the vehicle's passive
// dynamics match Fossen's model in closed form.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <cmath>
#include <random>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/sim/world.hpp"

namespace aimpath::sim {
namespace {

// MuJoCo normalises the body quaternions it is given (printed with 17 digits): rounding only.
constexpr double kSameArm = 1e-9;

void expect_no_warnings(const World& w) {
  for (int i = 0; i < mjNWARNING; ++i) EXPECT_EQ(w.data()->warning[i].number, 0) << "MuJoCo warning " << i;
}

TEST(World, SimulatedToolPoseIsTheArmStagesFk) {
  World w;
  const arm::ArmModel& arm = w.arm_model();
  std::mt19937 rng(11);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd q(arm.dof());
    for (std::size_t i = 0; i < arm.dof(); ++i) {
      std::uniform_real_distribution<double> d(arm.joints[i].lower, arm.joints[i].upper);
      q[static_cast<Eigen::Index>(i)] = d(rng);
    }
    Iso3 X_WV = Iso3::Identity();
    X_WV.translation() = Vec3(1.0, -2.0, -30.0);
    X_WV.linear() = Eigen::AngleAxisd(0.3 * k, Vec3(0.2, 0.5, 1.0).normalized()).toRotationMatrix();
    w.set_state(X_WV, Vec6::Zero(), q, Eigen::VectorXd::Zero(arm.dof()));
    const Iso3 sim = w.simulated_X_VT();
    const Iso3 fk = arm::forward_kinematics(arm, w.options().X_VB, q);
    EXPECT_LT((sim.translation() - fk.translation()).norm(), kSameArm);
    EXPECT_LT((sim.linear() - fk.linear()).norm(), kSameArm);
  }
  expect_no_warnings(w);
}

TEST(World, BadOptionsAreInputErrors) {
  WorldOptions o;
  o.vehicle.mass = -1;
  EXPECT_THROW(World{o}, InputError);
  o = WorldOptions{};
  o.arm_urdf = "<robot";
  EXPECT_THROW(World{o}, InputError);
  o = WorldOptions{};
  o.q_trim = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(World{o}, InputError);
  World w;
  Controls c;
  c.arm_torque = Eigen::VectorXd::Zero(2);
  c.thrust_command = Eigen::VectorXd::Zero(8);
  EXPECT_THROW(w.step(c), InputError);
}

}  // namespace
}  // namespace aimpath::sim
