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
  // A URDF the arm stage accepts but MuJoCo's compiler does not (principal moments that
  // break the triangle inequality): MuJoCo's message in an InputError.
  std::string urdf(arm::paper_arm_urdf());
  const std::string link2 = "<inertia ixx=\"0.005\" iyy=\"0.0833\" izz=\"0.0833\"";
  ASSERT_NE(urdf.find(link2), std::string::npos);
  urdf.replace(urdf.find(link2), link2.size(), "<inertia ixx=\"0.005\" iyy=\"0.0833\" izz=\"0.5\"");
  o = WorldOptions{};
  o.arm_urdf = urdf;
  try {
    World bad(o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("MuJoCo refuses the model"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  World w;
  Controls c;
  c.arm_torque = Eigen::VectorXd::Zero(2);
  c.thrust_command = Eigen::VectorXd::Zero(8);
  EXPECT_THROW(w.step(c), InputError);
}

WorldOptions vehicle_only() {
  WorldOptions o;
  o.with_arm = false;
  return o;
}

TEST(World, NeutralVehicleInStillWaterDoesNotDrift) {
  // Ballast: buoyancy = weight and the centre of gravity under the centre of buoyancy, so
  // with thrusters off in still water nothing moves. 5 s; any imbalance of 0.1 % of the
  // weight (1.1 N) would give 1.1/(117+m_A)·5 s ≈ 30 mm/s.
  World w(vehicle_only());
  double max_speed = 0.0, max_rate = 0.0;
  for (int i = 0; i < 2500; ++i) {
    w.step();
    max_speed = std::max(max_speed, w.nu_V().head<3>().norm());
    max_rate = std::max(max_rate, w.nu_V().tail<3>().norm());
  }
  EXPECT_LT(max_speed, 1e-3);
  EXPECT_LT(max_rate, 1e-3);
  expect_no_warnings(w);
}

TEST(World, TerminalSurgeSpeedIsTheQuadraticDampingsRoot) {
  // Constant thrust F in surge, thrusters at the centre of buoyancy's height (no pitch in
  // the steady state): at terminal speed F = X_u u + X_|u|u u², so
  // u = (−X_u + sqrt(X_u² + 4 X_|u|u F)) / (2 X_|u|u). The speed's time constant is
  // (m + m_A)/(X_u + 2 X_|u|u u) ≈ 0.5 s; 15 s is ~30 of them, the pitch transient
  // (restoring period ~6 s, damped) has died out by then.
  World w(vehicle_only());
  const HydroCoefficients& c = w.vehicle_hydro();
  const double F = 100.0;
  Vec6 tau = Vec6::Zero();
  tau[0] = F;
  Controls u;
  u.arm_torque = Eigen::VectorXd(0);
  u.thrust_command = w.allocator().allocate(tau).thrust;
  for (int i = 0; i < 7500; ++i) w.step(u);
  const double a = c.linear_damping[0], b = c.quadratic_damping[0];
  const double terminal = (-a + std::sqrt(a * a + 4 * b * F)) / (2 * b);
  const Vec6 nu = w.nu_V();
  EXPECT_NEAR(nu[0] / terminal, 1.0, 1e-3) << "terminal " << terminal << " m/s";
  EXPECT_LT(std::abs(nu[2]), 1e-3 * terminal);
  expect_no_warnings(w);
}

TEST(World, HeaveDisturbanceDecaysAsTheModelSays) {
  // Started at w0 in heave, thrusters off, neutral: (m + m_A,z) ẇ = −Z_w w − Z_|w|w |w| w,
  // whose solution for w0 > 0 is w(t) = a w0 e^{−at/M} / (a + b w0 (1 − e^{−at/M})) with
  // a = Z_w, b = Z_|w|w, M = m + m_A,z. The added mass is in it: without it the decay
  // would be M/m ≈ 1.3× faster. 3 s; the implicit step's error is O(dt) ≈ 0.1 %.
  World w(vehicle_only());
  const HydroCoefficients& c = w.vehicle_hydro();
  const double w0 = 0.5, a = c.linear_damping[2], b = c.quadratic_damping[2];
  const double M = w.ballast().total_mass + c.added_mass[2];
  Vec6 nu0 = Vec6::Zero();
  nu0[2] = w0;
  w.set_state(Iso3::Identity(), nu0, Eigen::VectorXd(0), Eigen::VectorXd(0));
  for (int i = 1; i <= 1500; ++i) {
    w.step();
    if (i % 250 == 0) {
      const double t = w.time();
      const double e = std::exp(-a * t / M);
      const double expected = a * w0 * e / (a + b * w0 * (1 - e));
      EXPECT_NEAR(w.nu_V()[2] / expected, 1.0, 5e-3) << "t = " << t;
    }
  }
  expect_no_warnings(w);
}

TEST(World, ThrustersRespondInFirstOrder) {
  // A step command f_c: f(t) = f_c (1 − e^{−t/T}); after T, 63.2 %. MuJoCo's filter is
  // integrated by Euler: (1 − dt/T)^{T/dt} = 0.3660 instead of e^{−1} = 0.3679.
  World w(vehicle_only());
  Controls u;
  u.arm_torque = Eigen::VectorXd(0);
  u.thrust_command = Eigen::VectorXd::Zero(8);
  u.thrust_command[4] = 200.0;  // beyond the 80 N limit: clamped
  u.thrust_command[0] = 40.0;
  for (int i = 0; i < 50; ++i) w.step(u);  // 0.1 s = T
  const double dt = 0.002, T = 0.1;
  const double reached = 1.0 - std::pow(1.0 - dt / T, T / dt);
  EXPECT_NEAR(w.thrust()[0], 40.0 * reached, 1e-9);
  EXPECT_NEAR(w.thrust()[4], 80.0 * reached, 1e-9);
}

TEST(World, AddedMassFollowsTheVehiclesAxes) {
  // The vehicle yawed 40° in the world, gliding along its own x at u0, thrusters off. The
  // added mass is put into MuJoCo's mass matrix in world axes (R M_A Rᵀ): right, the surge
  // decays as in heave's closed form with M = m + m_A,x, and no sway appears; were M_A
  // applied in the world's axes, the body would see a mix of m_A,x and m_A,y and veer.
  // G at B (BG = 0): every force passes through the origin, no pitch couples in.
  WorldOptions o = vehicle_only();
  o.vehicle.cg_below_cb = 0.0;
  World w(o);
  const HydroCoefficients& c = w.vehicle_hydro();
  const double u0 = 0.6, a = c.linear_damping[0], b = c.quadratic_damping[0];
  const double M = w.ballast().total_mass + c.added_mass[0];
  Iso3 X = Iso3::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Vec3::UnitZ()).toRotationMatrix();
  Vec6 nu0 = Vec6::Zero();
  nu0[0] = u0;
  w.set_state(X, nu0, Eigen::VectorXd(0), Eigen::VectorXd(0));
  for (int i = 0; i < 1000; ++i) w.step();
  const double e = std::exp(-a * w.time() / M);
  EXPECT_NEAR(w.nu_V()[0] / (a * u0 * e / (a + b * u0 * (1 - e))), 1.0, 5e-3);  // O(dt), as for heave
  EXPECT_LT(std::abs(w.nu_V()[1]), 1e-9);
  EXPECT_LT(w.nu_V().tail<3>().norm(), 1e-9);
}

TEST(World, LimpArmFallsInItsPlaneAndSettles) {
  // Zero torques, thrusters off: the arm (trimmed at q = 0, stretched ahead) sinks under its
  // net weight, swings and is damped by its drag. Everything is symmetric about the arm's
  // vertical plane, so waist and wrist roll stay at 0 and the vehicle neither sways, rolls
  // nor yaws; drag evaluated in a wrong frame (it once was: MuJoCo's mjOBJ_BODY velocity is
  // the inertial frame's) breaks the symmetry and, on the light wrist, the integration.
  World w;
  for (int i = 0; i < 2000; ++i) w.step();
  const Eigen::VectorXd q = w.q(), qd = w.qd();
  EXPECT_LT(std::abs(q[0]), 1e-9);
  EXPECT_LT(std::abs(q[3]), 1e-9);
  const Vec6 nu = w.nu_V();
  EXPECT_LT(std::abs(nu[1]) + std::abs(nu[3]) + std::abs(nu[5]), 1e-9);
  EXPECT_LT(qd.norm(), 2.0);  // damped: no blow-up after 4 s
  expect_no_warnings(w);
}


TEST(World, FailedThrusterGivesNoThrustAndTheOthersAreAllocated) {
  // Thruster 0 (a horizontal corner) fails: commanded full, it gives nothing, and the other
  // seven still produce a wrench within their authority exactly (surge 100 N, yaw 20 N·m).
  WorldOptions o;
  o.with_arm = false;
  World world(o);
  Vec6 tau = Vec6::Zero();
  tau[0] = 100.0;
  tau[5] = 20.0;
  EXPECT_GT(std::abs(world.allocate(tau).thrust[0]), 1.0);  // healthy: it takes a share
  EXPECT_TRUE(world.fail_thruster(0));
  const AllocationResult a = world.allocate(tau);
  EXPECT_EQ(a.thrust[0], 0.0);
  EXPECT_LT((world.allocator().matrix() * a.thrust - tau).norm(), 1e-9);
  Controls c;
  c.arm_torque = Eigen::VectorXd::Zero(0);
  c.thrust_command = Eigen::VectorXd::Constant(8, 0.0);
  c.thrust_command[0] = 80.0;
  for (int i = 0; i < 100; ++i) world.step(c);
  EXPECT_EQ(world.thrust()[0], 0.0);
  EXPECT_LT(world.nu_V().norm(), 1e-6);  // nothing pushed the vehicle
  EXPECT_THROW(world.fail_thruster(8), InputError);
  // With the four vertical thrusters gone heave is lost: the rest cannot give every wrench.
  for (std::size_t k = 0; k < world.options().thrusters.size(); ++k)
    if (world.options().thrusters[k].d_V.z() > 0.5) world.fail_thruster(k);
  EXPECT_FALSE(world.fail_thruster(1));
}

TEST(World, SceneryGeomsAreInTheModel) {
  WorldOptions o;
  o.with_arm = false;
  SceneryGeom rock;
  rock.name = "rock";
  rock.type = SceneryGeom::Type::kSphere;
  rock.X_WG.translation() = Vec3(1.0, 0.5, -1.4);
  rock.size = Vec3(0.1, 0.0, 0.0);
  o.scenery = {rock};
  World world(o);
  const int id = mj_name2id(world.model(), mjOBJ_GEOM, "rock");
  ASSERT_GE(id, 0);
  EXPECT_EQ(world.model()->geom_bodyid[id], 0);  // the world body
  EXPECT_NEAR(world.model()->geom_size[3 * id], 0.1, 1e-12);
  EXPECT_NEAR(world.model()->geom_pos[3 * id + 2], -1.4, 1e-12);
  o.scenery[0].size = Vec3(-1, 0, 0);
  EXPECT_THROW(World{o}, InputError);
}

}  // namespace
}  // namespace aimpath::sim
