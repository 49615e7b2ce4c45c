// Thrusters: their geometry on the vehicle, and the allocation of a body wrench to thrusts
// within their force limits. The first-order response of each thruster is MuJoCo's
// actuator filter (dyntype "filter": ḟ = (f_cmd − f)/T, f_cmd clamped to ±max), set up by
// the world from time_constant and max_thrust here.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/sim/hydrodynamics.hpp"

namespace aimpath::sim {

struct Thruster {
  std::string name;
  Vec3 p_V = Vec3::Zero();       // m, position in the vehicle frame
  Vec3 d_V = Vec3::UnitX();      // unit direction of positive thrust, vehicle frame
  double max_thrust = 80.0;      // N, |f| <= max (the same forward and reverse)
  double time_constant = 0.1;    // s, first-order response
};

/// The default: 8 vectored thrusters as on a small hovering or a light work-class vehicle
/// (the "heavy" layout of BlueROV2 Heavy, Girona 500's idea): 4 horizontal at the corners at
/// ±45° (surge, sway, yaw) at the height of the centre of buoyancy, 4 vertical (heave, roll,
/// pitch). Positions inside the Table 1 footprint 1.2 × 0.9 m. docs/simulator.md draws it.
std::vector<Thruster> default_thrusters();

/// B (6 × n): column i = [d_i; p_i × d_i], the body wrench about the vehicle origin per
/// newton of thruster i.
Eigen::Matrix<double, 6, Eigen::Dynamic> allocation_matrix(const std::vector<Thruster>& thrusters);

struct AllocationResult {
  Eigen::VectorXd thrust;  // n, N, each within ±max_thrust
  Vec6 achieved = Vec6::Zero();  // B · thrust
  bool saturated = false;        // some thruster at its limit
};

/// Wrench → thrusts: the least-squares solution of B f = τ within the box |f_i| <= max_i
/// (minimum norm where B f = τ has many solutions). The pseudo-inverse when it is within
/// the limits (the usual case, exact); else the redistributed pseudo-inverse (the saturated
/// thrusters fixed at their limits, the rest of τ over the others) as a feasible start,
/// refined by an active-set method (Lawson & Hanson's BVLS, Stark & Parker 1995) to the
/// box-constrained optimum, which redistribution alone does not reach.
class ThrustAllocator {
 public:
  /// Throws InputError for no thrusters, a non-unit direction, max_thrust or time_constant
  /// <= 0, or a layout that cannot produce every wrench (B of rank < 6).
  explicit ThrustAllocator(std::vector<Thruster> thrusters);

  AllocationResult allocate(const Vec6& tau) const;
  const std::vector<Thruster>& thrusters() const { return thrusters_; }
  const Eigen::Matrix<double, 6, Eigen::Dynamic>& matrix() const { return B_; }

 private:
  std::vector<Thruster> thrusters_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> B_;
  Eigen::MatrixXd pinv_;  // n × 6
};

}  // namespace aimpath::sim
