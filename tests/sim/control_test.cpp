// The controllers in closed loop, each against the figure it is built to meet: the system
// neutral with the arm held, hovering in a current, the arm tracking a joint trajectory,
// and the reaction feed-forward during a fast arm move.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>

#include <cmath>

#include "aimpath/arm/kinematics.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/sim/closed_loop.hpp"

namespace aimpath::sim {
namespace {

// A working pose of the paper's arm under the vehicle (the ballast is set for it): waist
// ahead, upper arm down and forward, forearm folded back, wrist pitched; clear of every
// limit and singularity.
Eigen::VectorXd work_pose() {
  Eigen::VectorXd q(5);
  q << 0.0, -0.9, 1.5, 0.0, 0.9;
  return q;
}

ClosedLoopOptions options_at_work_pose() {
  ClosedLoopOptions o;
  o.world.q_trim = work_pose();
  return o;
}

double angle_between(const Mat3& A, const Mat3& B) { return Eigen::AngleAxisd(A.transpose() * B).angle(); }

void expect_no_warnings(const World& w) {
  for (int i = 0; i < mjNWARNING; ++i) EXPECT_EQ(w.data()->warning[i].number, 0) << "MuJoCo warning " << i;
}

TEST(ArmInverseDynamics, ReactionIsZeroAtRestInTheTrimPose) {
  // Ballasted for q_trim: the system is neutral and its centre of gravity is under its
  // centre of buoyancy, so holding the vehicle needs no wrench. Elsewhere the arm's net
  // weight (weight − buoyancy of its links) tips the vehicle: the reaction is a moment
  // equal to that net weight times its lever change.
  World world(options_at_work_pose().world);
  ArmInverseDynamics id(world);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(5);
  const ArmDynamics at_trim = id.compute(world, work_pose(), zero, zero);
  EXPECT_LT(at_trim.vehicle_wrench_V.norm(), 1e-9);
  Eigen::VectorXd other = work_pose();
  other[0] = 0.5;  // waist turned: the arm's net weight moves sideways
  const ArmDynamics turned = id.compute(world, other, zero, zero);
  EXPECT_LT(turned.vehicle_wrench_V.head<3>().norm(), 1e-9);  // still neutral
  EXPECT_GT(std::abs(turned.vehicle_wrench_V[3]), 0.1);        // a roll moment to hold
  EXPECT_THROW(id.compute(world, zero.head(3), zero, zero), InputError);
}

TEST(ClosedLoop, NeutralSystemWithThrustersOffDoesNotDrift) {
  // Thrusters off, still water, the arm held in its trim pose by its controller: buoyancy
  // equals the weight of vehicle and arm and the centres are aligned, so the vehicle stays
  // put: drift < 1 mm/s over 10 s.
  ClosedLoopOptions o = options_at_work_pose();
  o.station_keeping_on = false;
  ClosedLoop loop(o);
  double max_speed = 0.0;
  for (int i = 0; i < 5000; ++i) {
    loop.step();
    max_speed = std::max(max_speed, loop.world().nu_V().head<3>().norm());
  }
  EXPECT_LT(max_speed, 1e-3);
  expect_no_warnings(loop.world());
}

TEST(ClosedLoop, HoversInACurrentWithin5cmAnd3Degrees) {
  // A 0.2 m/s current 30° off the bow with slow gusts (0.02 m/s RMS, seeded), switched on at
  // t = 0 on a vehicle at rest: ~40 N of drag to take up. The station keeping's integral
  // takes it over; the pose stays within 5 cm and 3° all the way (30 s).
  ClosedLoopOptions o = options_at_work_pose();
  o.world.current.speed = 0.2;
  o.world.current.direction_deg = 30.0;
  o.world.current.gust_rms = 0.02;
  o.world.current.seed = 42;
  ClosedLoop loop(o);
  const Iso3 X_WD = loop.vehicle_setpoint();
  double max_offset = 0.0, max_angle = 0.0, late_offset = 0.0;
  for (int i = 0; i < 15000; ++i) {
    loop.step();
    const Iso3 X = loop.world().X_WV();
    const double offset = (X.translation() - X_WD.translation()).norm();
    max_offset = std::max(max_offset, offset);
    max_angle = std::max(max_angle, angle_between(X.linear(), X_WD.linear()));
    if (i >= 10000) late_offset = std::max(late_offset, offset);
  }
  EXPECT_LT(max_offset, 0.05);
  EXPECT_LT(max_angle, 3.0 * M_PI / 180.0);
  EXPECT_LT(late_offset, 0.01);  // the integral has taken the current over
  RecordProperty("max_offset_mm", std::to_string(max_offset * 1e3));
  RecordProperty("max_angle_deg", std::to_string(max_angle * 180.0 / M_PI));
  expect_no_warnings(loop.world());
}

// q(t) = q0 + A (1 − cos(2π t / T)) / 2 per joint: starts at rest at q0, smooth.
ArmReference swing(const Eigen::VectorXd& q0, const Eigen::VectorXd& A, double T, double t) {
  const double w = 2.0 * M_PI / T;
  ArmReference r;
  r.q = q0 + A * (1.0 - std::cos(w * t)) / 2.0;
  r.qd = A * (w * std::sin(w * t) / 2.0);
  r.qdd = A * (w * w * std::cos(w * t) / 2.0);
  return r;
}

TEST(ClosedLoop, ArmTracksItsTrajectoryWithin5mmRms) {
  // Calm water, station keeping on; every joint swings through 0.5-0.8 rad and back in 4 s
  // (peak rates 0.4-0.6 rad/s, within the URDF's limits). The tool position error, by the
  // arm stage's FK of the simulated joints against that of the reference, in V: <= 5 mm RMS.
  ClosedLoop loop(options_at_work_pose());
  const arm::ArmModel& arm = loop.world().arm_model();
  const Iso3 X_VB = loop.world().options().X_VB;
  Eigen::VectorXd A(5);
  A << 0.6, 0.5, -0.6, 0.8, -0.5;
  const double T = 4.0, dt = loop.world().options().timestep;
  double sum_sq = 0.0, worst = 0.0;
  const int steps = 4000;
  for (int i = 0; i < steps; ++i) {
    loop.set_arm_reference(swing(work_pose(), A, T, i * dt));
    loop.step();
    // The state after the step against the reference at the step's end.
    const ArmReference r = swing(work_pose(), A, T, (i + 1) * dt);
    const double e = (arm::forward_kinematics(arm, X_VB, loop.world().q()).translation() -
                      arm::forward_kinematics(arm, X_VB, r.q).translation())
                         .norm();
    sum_sq += e * e;
    worst = std::max(worst, e);
  }
  const double rms = std::sqrt(sum_sq / steps);
  EXPECT_LT(rms, 0.005);
  RecordProperty("rms_mm", std::to_string(rms * 1e3));
  RecordProperty("max_mm", std::to_string(worst * 1e3));
  expect_no_warnings(loop.world());
}

struct Displacement {
  double position = 0.0, angle = 0.0;
};

// A fast move: waist, shoulder and elbow swing out and back in 4 s at up to the URDF's
// velocity limits (peaks 0.94, 0.79, 0.94 rad/s against 1.0, 0.8, 1.0), then 1 s of
// settling. The largest excursion of the vehicle from its setpoint.
Displacement fast_move(bool feedforward) {
  ClosedLoopOptions o = options_at_work_pose();
  o.reaction_feedforward = feedforward;
  ClosedLoop loop(o);
  const Iso3 X_WD = loop.vehicle_setpoint();
  Eigen::VectorXd A = Eigen::VectorXd::Zero(5);
  A << 1.2, 1.0, -1.2, 0.0, 0.0;
  const double T = 4.0, dt = loop.world().options().timestep;
  Displacement d;
  for (int i = 0; i < 2500; ++i) {
    const double t = i * dt;
    loop.set_arm_reference(swing(work_pose(), A, T, t < T ? t : 0.0));
    loop.step();
    const Iso3 X = loop.world().X_WV();
    d.position = std::max(d.position, (X.translation() - X_WD.translation()).norm());
    d.angle = std::max(d.angle, angle_between(X.linear(), X_WD.linear()));
  }
  expect_no_warnings(loop.world());
  return d;
}

TEST(ClosedLoop, ReactionFeedForwardReducesTheVehiclesDisplacement) {
  // Without the feed-forward the PID sees the arm's reaction only once the vehicle has
  // moved; with it the thrusters answer the reaction as it arises (the paper's combined
  // system). Both the position and the attitude excursion at least halve.
  const Displacement without = fast_move(false);
  const Displacement with = fast_move(true);
  EXPECT_LT(with.position, 0.5 * without.position);
  EXPECT_LT(with.angle, 0.5 * without.angle);
  RecordProperty("without_mm_deg",
                 std::to_string(without.position * 1e3) + " " + std::to_string(without.angle * 180 / M_PI));
  RecordProperty("with_mm_deg", std::to_string(with.position * 1e3) + " " + std::to_string(with.angle * 180 / M_PI));
}

}  // namespace
}  // namespace aimpath::sim
