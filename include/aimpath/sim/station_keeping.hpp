// Station keeping: a 6-DOF PID on the vehicle's pose (position in the world, attitude as
// the rotation vector of R_WVᵀ R_WD) in the vehicle frame, plus a feed-forward wrench (the
// arm's reaction from its inverse dynamics), allocated to the thrusters within their
// limits. The gains place the three poles of each axis at −ω on the axis' inertia
// (rigid + added mass): K_p = 3ω² M, K_d = 3ω M, K_i = ω³ M (damping and restoring ignored).
#pragma once

#include <Eigen/Core>

#include "aimpath/core/types.hpp"
#include "aimpath/sim/hydrodynamics.hpp"
#include "aimpath/sim/thrusters.hpp"
#include "aimpath/sim/world.hpp"

namespace aimpath::sim {

struct StationKeepingGains {
  double linear_bandwidth = 1.5;   // rad/s, ω of surge, sway, heave
  double angular_bandwidth = 2.0;  // rad/s, ω of roll, pitch, yaw
  /// |integral term| per axis as a fraction of what the thrusters can give along it.
  double integral_limit = 0.5;
};

struct StationKeepingOutput {
  Eigen::VectorXd thrust_command;  // one per thruster, N
  Vec6 wrench_V = Vec6::Zero();    // demanded: PID + feed-forward
  Vec6 achieved_V = Vec6::Zero();  // what the allocation gives (saturation)
};

class StationKeeping {
 public:
  /// Throws InputError if a gain is not finite and > 0.
  StationKeeping(const World& world, const StationKeepingGains& gains = {});

  /// One control step of dt: holds X_WD (the desired vehicle pose); feedforward_V is added
  /// to the PID wrench (e.g. ArmDynamics::vehicle_wrench_V). The integral does not grow while
  /// the allocation saturates (anti-windup).
  StationKeepingOutput update(const World& world, const Iso3& X_WD, const Vec6& feedforward_V, double dt);
  /// The same on the navigation's pose X_WV_measured instead of the true one (the twist is
  /// still the world's: a DVL measures it far better than the position drifts).
  StationKeepingOutput update(const World& world, const Iso3& X_WV_measured, const Iso3& X_WD,
                              const Vec6& feedforward_V, double dt);
  void reset() { integral_.setZero(); }

 private:
  StationKeepingGains gains_;
  Vec6 kp_, kd_, ki_, integral_max_;
  Vec6 integral_ = Vec6::Zero();  // [∫ position error (world); ∫ attitude error (vehicle)]
};

}  // namespace aimpath::sim
