// Hydrodynamics after Fossen (Handbook of Marine Craft Hydrodynamics and Motion Control,
// 2011, the paper's [43]): added mass M_A, linear and quadratic damping D(ν_r) in the
// velocity relative to the water ν_r, and the restoring forces g(η). Pure functions on
// body-frame 6-vectors, testable without MuJoCo. docs/simulator.md derives every number.
// Frames: body frame b with x forward, y left, z up (REP-103, the design's vehicle frame V,
// not Fossen's z-down frame); 6-vectors are [linear; angular], wrenches [force; moment]
// about the body origin, all in body coordinates.
#pragma once

#include <Eigen/Core>

#include "aimpath/core/types.hpp"

namespace aimpath::sim {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

/// Sea water at 10 °C (Fossen Table 8.1 ~1025 kg/m³) and standard gravity.
inline constexpr double kWaterDensity = 1025.0;  // kg/m³
inline constexpr double kGravity = 9.81;         // m/s²

/// Diagonal Fossen coefficients about the body origin, each >= 0 in this sign convention
/// (added_mass = −X_u̇ …, linear = −X_u …, quadratic = −X_|u|u …).
struct HydroCoefficients {
  Vec6 added_mass = Vec6::Zero();         // kg (0-2), kg·m² (3-5)
  Vec6 linear_damping = Vec6::Zero();     // N·s/m, N·m·s/rad
  Vec6 quadratic_damping = Vec6::Zero();  // N·s²/m², N·m·s²/rad²
};

/// The box the vehicle occupies (Table 1: L × H × W = 1.2 × 1.5 × 0.9 m) and how its
/// coefficients are derived from it (docs/simulator.md, "Vehicle coefficients").
struct VehicleShape {
  double length = 1.2;  // m, along x
  double width = 0.9;   // m, along y
  double height = 1.5;  // m, along z
  double drag_coefficient = 0.8;       // C_D of an open-frame work vehicle, each face
  double linear_crossover_speed = 0.2;  // m/s (rad/s for rotation: the same in rad·m/s / m)
};

/// Added mass of a solid ellipsoid with semi-axes a (x), b (y), c (z) in a fluid of density
/// rho, by Lamb's potential-flow coefficients α0, β0, γ0 (Lamb 1932, ch. VI; Imlay 1961;
/// the prolate-spheroid special case is in Fossen 2011). Precondition: a, b, c > 0.
Vec6 ellipsoid_added_mass(double a, double b, double c, double rho = kWaterDensity);

/// The vehicle's coefficients: quadratic damping ½ρ C_D A per face (strip integration for
/// the rotations), linear damping = quadratic × crossover speed, added mass of the
/// ellipsoid with the box's proportions and the vehicle's displaced volume.
/// Throws InputError if a dimension, C_D, the speed or the volume is not finite and > 0.
HydroCoefficients vehicle_coefficients(const VehicleShape& shape, double displaced_volume,
                                       double rho = kWaterDensity);

/// Damping wrench −D(ν_r)ν_r = −(D_L + D_Q|ν_r|)ν_r, elementwise (Fossen's
/// diagonal linear + quadratic model). nu_r: body-frame velocity relative to the water.
Vec6 damping_wrench(const HydroCoefficients& c, const Vec6& nu_r);

/// Added-mass Coriolis–centripetal wrench −C_A(ν_r)ν_r for a diagonal M_A (Fossen's
/// C_A for M_A = M_Aᵀ): with a = M_A ν_r = [a1; a2], C_A(ν)ν = [ω × a1; v × a1 + ω × a2]. Contains the
/// Munk moment.
Vec6 added_mass_coriolis_wrench(const HydroCoefficients& c, const Vec6& nu_r);

/// Restoring wrench −g(η) in body coordinates (Fossen's g(η) for a submerged body, in a z-up frame): weight W
/// at the centre of gravity r_G and buoyancy B at the centre of buoyancy r_B (body frame,
/// relative to the body origin), R_WB the body's orientation in a z-up world.
Vec6 restoring_wrench(double weight, double buoyancy, const Vec3& r_G, const Vec3& r_B, const Mat3& R_WB);

/// A slender link as a cylinder for cross-flow drag (Morison's drag term, strip theory):
/// from p0 to p1 in the link's body frame, diameter d, normal drag coefficient C_D (the
/// cylinder's 1.0-1.2), axial skin friction neglected.
struct LinkHydro {
  Vec3 p0 = Vec3::Zero(), p1 = Vec3::Zero();  // m, body frame
  double diameter = 0.08;                      // m
  double drag_coefficient = 1.1;               // smooth cylinder, subcritical Re
  int strips = 4;                              // strips for the integration along the link

  double length() const { return (p1 - p0).norm(); }
  double volume() const;               // m³: π d²/4 · length
  Vec3 centre() const { return 0.5 * (p0 + p1); }  // the centre of buoyancy
};

/// Cross-flow drag of a link moving with body twist nu_r = [v; ω] (body frame, relative to
/// the water, velocity of the body origin): the sum over strips of ½ρ C_D d ds |v_n| v_n at
/// the strip centres, where v_n is the velocity normal to the link axis. Returns the wrench
/// about the body origin in body coordinates; zero for a link of zero length.
Vec6 link_drag_wrench(const LinkHydro& link, const Vec6& nu_r, double rho = kWaterDensity);

}  // namespace aimpath::sim
