// The arm's control: computed torque from MuJoCo's inverse dynamics (mj_inverse, on a
// workspace of its own) plus PD on the joint trajectory; and, from the same inverse
// dynamics, the wrench the vehicle must receive to stay unaccelerated while the arm moves
// (the reaction the station keeping feeds forward: the paper's combined system, §6).
#pragma once

#include <Eigen/Core>

#include <memory>

#include "aimpath/sim/hydrodynamics.hpp"
#include "aimpath/sim/world.hpp"

namespace aimpath::sim {

struct ArmDynamics {
  Eigen::VectorXd tau;         // dof(), N·m: joint torques for the given motion
  Vec6 vehicle_wrench_V = Vec6::Zero();  // wrench on the vehicle about V's origin, in V, that
                                         // holds it unaccelerated (zero when at rest, trimmed)
};

/// Inverse dynamics of the arm on the vehicle at the world's current pose, the vehicle at
/// rest, in still water (what a controller on the vehicle can know: its own arm's motion,
/// not the current): τ = M(q) q̈ + c(q, q̇) − (buoyancy and the links' drag), with the
/// vehicle's generalized acceleration held at zero.
class ArmInverseDynamics {
 public:
  /// Precondition: world.has_arm(). The workspace is tied to world's model.
  explicit ArmInverseDynamics(const World& world);
  ~ArmInverseDynamics();
  ArmInverseDynamics(ArmInverseDynamics&&) noexcept;
  ArmInverseDynamics& operator=(ArmInverseDynamics&&) noexcept;

  /// q, qd, qdd: dof() each. Throws InputError on a size mismatch.
  ArmDynamics compute(const World& world, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                      const Eigen::VectorXd& qdd);

 private:
  struct Workspace;
  std::unique_ptr<Workspace> ws_;
};

struct ArmGains {
  double natural_frequency = 20.0;  // rad/s, of the error dynamics ë + 2ζω ė + ω² e = 0
  double damping_ratio = 1.0;
};

struct ArmReference {
  Eigen::VectorXd q, qd, qdd;  // dof() each
};

/// Computed torque: τ = ID(q, q̇, q̈_d + K_p (q_d − q) + K_d (q̇_d − q̇)), K_p = ω², K_d = 2ζω
/// (Craig ch. 10), clamped to the URDF's effort limits. The vehicle wrench is that of the
/// unclamped torque (while an effort limit binds it over-states the reaction).
class ArmController {
 public:
  /// Throws InputError if the world has no arm or a gain is not finite and > 0.
  ArmController(const World& world, const ArmGains& gains = {});
  ArmDynamics update(const World& world, const ArmReference& reference);
  const ArmGains& gains() const { return gains_; }

 private:
  ArmGains gains_;
  ArmInverseDynamics dynamics_;
};

}  // namespace aimpath::sim
