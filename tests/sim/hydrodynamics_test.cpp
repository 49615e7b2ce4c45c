// Fossen's terms against closed forms: Lamb's coefficients of a sphere and of a prolate
// spheroid (as in Fossen 2011), the damping and restoring wrenches by hand, the
// link drag against one strip's exact integral, and the seeded current.
#include <gtest/gtest.h>

#include <cmath>

#include "aimpath/core/error.hpp"
#include "aimpath/sim/current.hpp"
#include "aimpath/sim/hydrodynamics.hpp"

namespace aimpath::sim {
namespace {

// Simpson's rule with 4000 intervals on a smooth integrand: ~1e-12 relative.
constexpr double kQuadrature = 1e-9;

TEST(Hydrodynamics, SphereAddedMassIsHalfTheDisplacedMass) {
  const double r = 0.4;
  const Vec6 m = ellipsoid_added_mass(r, r, r, 1000.0);
  const double half = 0.5 * 1000.0 * 4.0 / 3.0 * M_PI * r * r * r;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(m[i] / half, 1.0, kQuadrature);
  for (int i = 3; i < 6; ++i) EXPECT_EQ(m[i], 0.0);  // no added inertia for a sphere
}

TEST(Hydrodynamics, ProlateSpheroidMatchesFossen) {
  // Fossen (2011), prolate spheroid: e = 1 − (b/a)², α0 = 2(1−e²)/e³ (½ ln((1+e)/(1−e)) − e),
  // β0 = 1/e² − (1−e²)/(2e³) ln((1+e)/(1−e)); X_u̇ = −α0/(2−α0) m, Y_v̇ = −β0/(2−β0) m,
  // M_q̇ = −(1/5)(b²−a²)²(α0−β0)/(2(b²−a²)+(b²+a²)(β0−α0)) m.
  const double a = 1.0, b = 0.25, rho = 1025.0;
  const double e = std::sqrt(1.0 - (b / a) * (b / a));
  const double ln = std::log((1 + e) / (1 - e));
  const double alpha = 2 * (1 - e * e) / (e * e * e) * (0.5 * ln - e);
  const double beta = 1 / (e * e) - (1 - e * e) / (2 * e * e * e) * ln;
  const double mf = rho * 4.0 / 3.0 * M_PI * a * b * b;
  const Vec6 m = ellipsoid_added_mass(a, b, b, rho);
  EXPECT_NEAR(m[0] / (alpha / (2 - alpha) * mf), 1.0, kQuadrature);
  EXPECT_NEAR(m[1] / (beta / (2 - beta) * mf), 1.0, kQuadrature);
  EXPECT_NEAR(m[2] / (beta / (2 - beta) * mf), 1.0, kQuadrature);
  EXPECT_EQ(m[3], 0.0);  // roll about the axis of revolution
  const double pitch =
      0.2 * std::pow(b * b - a * a, 2) * (alpha - beta) / (2 * (b * b - a * a) + (b * b + a * a) * (beta - alpha)) * mf;
  // The rotational formula divides by a difference of the coefficients: 100× the error.
  EXPECT_NEAR(m[4] / pitch, 1.0, 100 * kQuadrature);
  EXPECT_NEAR(m[5] / pitch, 1.0, 100 * kQuadrature);
}

TEST(Hydrodynamics, VehicleCoefficientsFromTable1) {
  // ½ρC_D A per face: 0.5·1025·0.8·(0.9·1.5) = 553.5 N·s²/m² in surge.
  const HydroCoefficients c = vehicle_coefficients(VehicleShape{}, 0.12);
  EXPECT_NEAR(c.quadratic_damping[0], 553.5, 1e-9);
  EXPECT_NEAR(c.quadratic_damping[1], 0.5 * 1025 * 0.8 * 1.2 * 1.5, 1e-9);
  EXPECT_NEAR(c.quadratic_damping[2], 0.5 * 1025 * 0.8 * 1.2 * 0.9, 1e-9);
  EXPECT_NEAR(c.linear_damping[0], 553.5 * 0.2, 1e-9);
  for (int i = 0; i < 6; ++i) {
    EXPECT_GT(c.added_mass[i], 0.0);
    EXPECT_GT(c.linear_damping[i], 0.0);
  }
  // Broadside the most water moves: most added mass across the narrow width (y, 0.9 m),
  // least along the tall axis (z, 1.5 m).
  EXPECT_LT(c.added_mass[2], c.added_mass[0]);
  EXPECT_LT(c.added_mass[0], c.added_mass[1]);
  VehicleShape bad;
  bad.length = 0.0;
  EXPECT_THROW(vehicle_coefficients(bad, 0.12), InputError);
  EXPECT_THROW(vehicle_coefficients(VehicleShape{}, -1.0), InputError);
}

TEST(Hydrodynamics, DampingOpposesMotionWithLinearAndQuadraticParts) {
  HydroCoefficients c;
  c.linear_damping << 10, 20, 30, 1, 2, 3;
  c.quadratic_damping << 100, 200, 300, 10, 20, 30;
  Vec6 nu;
  nu << 0.5, -0.2, 0.1, 0.3, -0.4, 0.05;
  const Vec6 w = damping_wrench(c, nu);
  for (int i = 0; i < 6; ++i)
    EXPECT_DOUBLE_EQ(w[i], -(c.linear_damping[i] + c.quadratic_damping[i] * std::abs(nu[i])) * nu[i]);
}

TEST(Hydrodynamics, AddedMassCoriolisDoesNoWorkAndHasTheMunkMoment) {
  HydroCoefficients c;
  c.added_mass << 50, 120, 80, 4, 9, 6;
  Vec6 nu;
  nu << 0.4, 0.1, -0.2, 0.05, -0.1, 0.2;
  // Fossen Property 6.2: C_A skew-symmetric, so νᵀ C_A(ν) ν = 0.
  EXPECT_NEAR(nu.dot(added_mass_coriolis_wrench(c, nu)), 0.0, 1e-12);
  // Munk moment of a body moving at u along x and w along z: M = −(Z_ẇ − X_u̇) u w about y
  // (in z-down frames the sign flips with w; here v × a1 about y:
  // −(u·m_z·w − w·m_x·u) = −(m_z − m_x) u w).
  Vec6 uw = Vec6::Zero();
  uw[0] = 0.5;
  uw[2] = 0.3;
  EXPECT_NEAR(added_mass_coriolis_wrench(c, uw)[4], (c.added_mass[2] - c.added_mass[0]) * 0.5 * 0.3, 1e-12);
}

TEST(Hydrodynamics, RestoringWrenchRightsARolledVehicle) {
  // Fossen's g(η) for W = B and r_B − r_G = (0, 0, BG): roll moment −W·BG·sin φ.
  const double W = 1000.0, BG = 0.05, phi = 0.3;
  const Mat3 R = Eigen::AngleAxisd(phi, Vec3::UnitX()).toRotationMatrix();
  const Vec6 g = restoring_wrench(W, W, Vec3(0, 0, -BG), Vec3::Zero(), R);
  EXPECT_NEAR(g.head<3>().norm(), 0.0, 1e-12);
  EXPECT_NEAR(g[3], -W * BG * std::sin(phi), 1e-12);
  EXPECT_NEAR(g[4], 0.0, 1e-12);
  // Heavier than buoyant: net force down in the world.
  const Vec6 h = restoring_wrench(1100.0, 1000.0, Vec3::Zero(), Vec3::Zero(), R);
  EXPECT_NEAR((R * h.head<3>() - Vec3(0, 0, -100.0)).norm(), 0.0, 1e-12);
}

TEST(Hydrodynamics, LinkDragMatchesTheExactIntegral) {
  // A link along x from 0 to L, translating at v along y: F = −½ρ C_D d L v|v|, at L/2.
  LinkHydro link;
  link.p1 = Vec3(0.5, 0, 0);
  link.diameter = 0.08;
  link.drag_coefficient = 1.1;
  Vec6 nu = Vec6::Zero();
  nu[1] = 0.7;
  const Vec6 w = link_drag_wrench(link, nu, 1025.0);
  const double F = 0.5 * 1025.0 * 1.1 * 0.08 * 0.5 * 0.7 * 0.7;
  EXPECT_NEAR(w[1], -F, 1e-9);
  EXPECT_NEAR(w[5], -F * 0.25, 1e-9);
  // Axial motion: no cross-flow drag.
  Vec6 axial = Vec6::Zero();
  axial[0] = 1.0;
  EXPECT_NEAR(link_drag_wrench(link, axial).norm(), 0.0, 1e-12);
  // Spinning about z at ω: moment −½ρC_D d ω² ∫ r³ dr; with n strips the midpoint sum of r³.
  Vec6 spin = Vec6::Zero();
  spin[5] = 2.0;
  link.strips = 400;
  const double exact = 0.5 * 1025.0 * 1.1 * 0.08 * 4.0 * std::pow(0.5, 4) / 4.0;
  EXPECT_NEAR(link_drag_wrench(link, spin)[5] / -exact, 1.0, 1e-4);  // midpoint rule, 400 strips
  EXPECT_NEAR(link.volume(), M_PI * 0.04 * 0.04 * 0.5, 1e-15);
}

TEST(Current, SeededGustsAreRepeatableSmoothAndOfTheirRms) {
  CurrentParams p;
  p.speed = 0.2;
  p.direction_deg = 90.0;
  p.gust_rms = 0.05;
  p.seed = 7;
  const Current a(p), b(p);
  p.seed = 8;
  const Current other(p);
  EXPECT_EQ(a.velocity(12.3), b.velocity(12.3));
  EXPECT_NE(a.velocity(12.3), other.velocity(12.3));
  // The acceleration is the derivative (central difference, h = 1e-4 s: error ~h²·ω³A).
  for (double t : {0.0, 5.0, 33.3}) {
    const Vec3 fd = (a.velocity(t + 1e-4) - a.velocity(t - 1e-4)) / 2e-4;
    EXPECT_LT((fd - a.acceleration(t)).norm(), 1e-8);
  }
  // Mean and RMS over a long window (many periods): within a few % of the parameters.
  double sum_x = 0, sum_y = 0, sq_x = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Vec3 v = a.velocity(i * 0.05);
    sum_x += v.x();
    sum_y += v.y();
    sq_x += v.x() * v.x();
  }
  EXPECT_NEAR(sum_y / n, 0.2, 0.01);
  EXPECT_NEAR(std::sqrt(sq_x / n - std::pow(sum_x / n, 2)), 0.05, 0.005);
  CurrentParams bad;
  bad.speed = -1;
  EXPECT_THROW(Current{bad}, InputError);
  bad = CurrentParams{};
  bad.gust_period_min = 0;
  EXPECT_THROW(Current{bad}, InputError);
}

}  // namespace
}  // namespace aimpath::sim
