// The analytic scene against closed forms: plane and cylinder intersections, finite
// differences for the gradient, and a brute-force fixed-step march for the bottom.
#include "aimpath/scene/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace aimpath::scene {
namespace {

// Bisection brackets the bottom to ~1e-13 m; 1e-9 leaves room for the rounding of
// sin() sums and of origin + t·direction at metre ranges.
constexpr double kOnSurface = 1e-9;
// Closed-form intersections agree with ours up to double rounding at metre scale.
constexpr double kClosedForm = 1e-9;

Scene flat_scene(double z0, Eigen::Vector2d slope) {
  Scene s;
  s.z0 = z0;
  s.slope = slope;
  return s;
}

TEST(SceneIntersect, TiltedPlaneMatchesClosedForm) {
  const Scene scene = flat_scene(-2.0, Eigen::Vector2d(0.1, -0.05));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Vec3 o(u(rng), u(rng), 0.5 * u(rng));
    const Vec3 d(u(rng), u(rng), -1.0);
    // o_z + t d_z = z0 + s·(o_xy + t d_xy)
    const double t_exact = (scene.z0 + scene.slope.dot(o.head<2>()) - o.z()) /
                           (d.z() - scene.slope.dot(d.head<2>()));
    const auto hit = intersect(scene, o, d, 100.0);
    ASSERT_TRUE(hit) << "ray " << i;
    EXPECT_NEAR(hit->t, t_exact, kClosedForm) << "ray " << i;
    EXPECT_EQ(hit->part, SurfacePart::kBottom);
    const Vec3 n_exact = Vec3(-0.1, 0.05, 1.0).normalized();
    EXPECT_LT((hit->n_V - n_exact).norm(), 1e-12);
  }
}

TEST(SceneIntersect, TIsInUnitsOfDirectionLength) {
  const Scene scene = flat_scene(-2.0, Eigen::Vector2d::Zero());
  const auto unit = intersect(scene, Vec3::Zero(), Vec3(0, 0, -1), 10.0);
  const auto long_dir = intersect(scene, Vec3::Zero(), Vec3(0, 0, -4), 10.0);
  ASSERT_TRUE(unit && long_dir);
  EXPECT_NEAR(unit->t, 2.0, kClosedForm);
  EXPECT_NEAR(long_dir->t, 0.5, kClosedForm);
  EXPECT_FALSE(intersect(scene, Vec3::Zero(), Vec3(0, 0, -4), 0.4));  // t_max in |d| units
}

TEST(SceneIntersect, VerticalRayOntoPipeTopIsAxisPlusRadius) {
  const Scene scene = default_scene();
  const Pipe& pipe = *scene.pipe;
  for (double y : {-0.8, 0.0, 0.37, 1.2}) {
    const Vec3 o(pipe.p_V_axis.x(), y, 0.0);
    const auto hit = intersect(scene, o, -Vec3::UnitZ(), 10.0);
    ASSERT_TRUE(hit);
    EXPECT_EQ(hit->part, SurfacePart::kPipe);
    EXPECT_NEAR(hit->p_V.z(), pipe.p_V_axis.z() + pipe.radius, kClosedForm);
    EXPECT_LT((hit->n_V - Vec3::UnitZ()).norm(), 1e-9);
    EXPECT_NEAR(surface_height(scene, o.x(), y), pipe.p_V_axis.z() + pipe.radius, kClosedForm);
  }
}

TEST(SceneIntersect, VerticalRayOffAxisHitsCircleClosedForm) {
  const Scene scene = default_scene();
  const Pipe& pipe = *scene.pipe;  // along y: the cross-section is a circle in (x, z)
  for (double s : {-0.12, -0.05, 0.03, 0.1}) {
    const auto hit = intersect(scene, Vec3(pipe.p_V_axis.x() + s, 0.2, 0.0), -Vec3::UnitZ(), 10.0);
    ASSERT_TRUE(hit);
    EXPECT_EQ(hit->part, SurfacePart::kPipe);
    const double z_exact = pipe.p_V_axis.z() + std::sqrt(pipe.radius * pipe.radius - s * s);
    EXPECT_NEAR(hit->p_V.z(), z_exact, kClosedForm);
    const Vec3 n_exact = Vec3(s, 0.0, z_exact - pipe.p_V_axis.z()) / pipe.radius;
    EXPECT_LT((hit->n_V - n_exact).norm(), 1e-9);
  }
}

TEST(SceneIntersect, SlantedRayOntoPipeMatchesCircleIntersection) {
  // Ray in the x–z plane towards the pipe's near side, below its equator's height range.
  Scene scene = flat_scene(-3.0, Eigen::Vector2d::Zero());
  Pipe pipe;
  pipe.heading = std::numbers::pi / 2;
  pipe.radius = 0.2;
  pipe.p_V_axis = Vec3(1.0, 0.0, -1.0);
  scene.pipe = pipe;
  const Vec3 o(0.0, 0.5, -1.0);
  const Vec3 d(1.0, 0.3, -0.1);  // the y component does not change the (x, z) section
  // (o_x + t d_x − 1)² + (o_z + t d_z + 1)² = r²  →  quadratic in t
  const double a = d.x() * d.x() + d.z() * d.z();
  const double b = 2 * ((o.x() - 1.0) * d.x() + (o.z() + 1.0) * d.z());
  const double c = (o.x() - 1.0) * (o.x() - 1.0) + (o.z() + 1.0) * (o.z() + 1.0) - 0.04;
  const double t_exact = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a);
  const auto hit = intersect(scene, o, d, 10.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->part, SurfacePart::kPipe);
  EXPECT_NEAR(hit->t, t_exact, kClosedForm);
}

TEST(SceneIntersect, MissesAndDegenerateRays) {
  const Scene scene = default_scene();
  EXPECT_FALSE(intersect(scene, Vec3::Zero(), Vec3(0.3, 0.1, 1.0), 50.0));   // upwards
  EXPECT_FALSE(intersect(scene, Vec3::Zero(), Vec3::Zero(), 50.0));          // no direction
  EXPECT_FALSE(intersect(scene, Vec3::Zero(), -Vec3::UnitZ(), 1.0));         // too short
  EXPECT_FALSE(intersect(scene, Vec3(0, 0, -3), -Vec3::UnitZ(), 50.0));      // under the bottom
  EXPECT_FALSE(intersect(scene, scene.pipe->p_V_axis, -Vec3::UnitZ(), 50.0));  // in the pipe
  EXPECT_FALSE(intersect(scene, Vec3::Zero(), -Vec3::UnitZ(), std::nan("")));
  // A horizontal ray along the pipe axis direction over the bottom never comes down.
  EXPECT_FALSE(intersect(flat_scene(-1.0, Eigen::Vector2d::Zero()), Vec3::Zero(), Vec3::UnitX(),
                         std::numeric_limits<double>::infinity()));
}

TEST(SceneIntersect, BottomHitsLieOnHeightfield) {
  const Scene scene = default_scene(3);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int bottom_hits = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec3 d(0.9 + u(rng), u(rng), -0.4 + 0.3 * u(rng));  // grazing to steep
    const auto hit = intersect(scene, Vec3(0, 0, -0.3), d, 20.0);
    if (!hit) continue;
    if (hit->part == SurfacePart::kBottom) {
      ++bottom_hits;
      EXPECT_LT(std::abs(hit->p_V.z() - bottom_height(scene, hit->p_V.x(), hit->p_V.y())),
                kOnSurface);
    } else {
      const Vec3 r = hit->p_V - scene.pipe->p_V_axis;
      EXPECT_LT(std::abs(std::hypot(r.x(), r.z()) - scene.pipe->radius), kOnSurface);
    }
  }
  EXPECT_GT(bottom_hits, 300);
}

TEST(SceneIntersect, FirstHitAgreesWithBruteForceFixedStepMarch) {
  // A fixed step of 0.2 mm, far below the 0.15 m shortest rough wavelength, finds the
  // first sign change of z − h; the adaptive march must not step over it.
  constexpr double kStep = 2e-4;
  Scene scene = default_scene(5);
  scene.pipe.reset();
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 o(0.8, -0.2, -1.2);  // low over the rough patch, so rays graze its bumps
  for (int i = 0; i < 60; ++i) {
    const Vec3 d = Vec3(0.9 + 0.2 * u(rng), -0.5 + 0.3 * u(rng), -0.15 + 0.1 * u(rng)).normalized();
    double t_brute = -1.0;
    for (double t = 0.0; t < 4.0; t += kStep) {
      const Vec3 p = o + t * d;
      if (p.z() <= bottom_height(scene, p.x(), p.y())) {
        t_brute = t;
        break;
      }
    }
    const auto hit = intersect(scene, o, d, 4.0);
    if (t_brute < 0.0) {
      EXPECT_FALSE(hit) << "ray " << i;
      continue;
    }
    ASSERT_TRUE(hit) << "ray " << i;
    EXPECT_LE(hit->t, t_brute + 1e-12) << "ray " << i;
    EXPECT_GT(hit->t, t_brute - kStep) << "ray " << i;
  }
}

TEST(SceneHeight, GradientMatchesFiniteDifferences) {
  const Scene scene = default_scene(2);
  constexpr double kH = 1e-6;
  // Central differences: error O(h² · h''') plus rounding ~1e-16/h.
  constexpr double kTolerance = 1e-7;
  const RoughPatch& rough = *scene.rough;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    // Half the points inside the rough patch, where the window's derivative matters.
    const Eigen::Vector2d q = i % 2 ? Eigen::Vector2d(rough.centre + 0.99 * rough.radius * Eigen::Vector2d(u(rng), u(rng)) / std::sqrt(2.0))
                                    : Eigen::Vector2d(2.0 * u(rng), 2.0 * u(rng));
    const Eigen::Vector2d g = bottom_gradient(scene, q.x(), q.y());
    const double gx = (bottom_height(scene, q.x() + kH, q.y()) - bottom_height(scene, q.x() - kH, q.y())) / (2 * kH);
    const double gy = (bottom_height(scene, q.x(), q.y() + kH) - bottom_height(scene, q.x(), q.y() - kH)) / (2 * kH);
    EXPECT_NEAR(g.x(), gx, kTolerance);
    EXPECT_NEAR(g.y(), gy, kTolerance);
  }
}

TEST(SceneHeight, SlopeBoundHoldsOnDenseGrid) {
  const Scene scene = default_scene(4);
  const double bound = bottom_slope_bound(scene);
  double worst = 0.0;
  for (double x = -1.0; x <= 3.0; x += 0.005)
    for (double y = -1.5; y <= 1.5; y += 0.02)
      worst = std::max(worst, bottom_gradient(scene, x, y).norm());
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.2 * bound);  // a bound far above the real slope would make marching slow
}

TEST(SceneHeight, WindowFadesRoughPatchToZeroAtRim) {
  Scene with = default_scene(1);
  Scene without = with;
  without.rough.reset();
  const RoughPatch& r = *with.rough;
  for (double a = 0.0; a < 2 * std::numbers::pi; a += 0.3) {
    const Eigen::Vector2d q = r.centre + r.radius * Eigen::Vector2d(std::cos(a), std::sin(a));
    EXPECT_NEAR(bottom_height(with, q.x(), q.y()), bottom_height(without, q.x(), q.y()), 1e-15);
  }
  EXPECT_NE(bottom_height(with, r.centre.x(), r.centre.y()),
            bottom_height(without, r.centre.x(), r.centre.y()));
}

TEST(SceneHeight, UpperSurfaceIsMaxOfBottomAndPipeTop) {
  const Scene scene = default_scene();
  const Pipe& pipe = *scene.pipe;
  for (double s_step = -0.2; s_step <= 0.2; s_step += 0.01) {
    for (double y : {-0.6, 0.0, 0.8}) {
      const double x = pipe.p_V_axis.x() + s_step;
      const double s = x - pipe.p_V_axis.x();  // the offset x really has, after rounding
      // At the pipe's silhouette (|s| = r) dz/ds is infinite, so a rounding of s moves z
      // arbitrarily: skip it.
      if (std::abs(std::abs(s) - pipe.radius) < 1e-6) continue;
      const double h = bottom_height(scene, x, y);
      const double top = std::abs(s) <= pipe.radius
                             ? pipe.p_V_axis.z() + std::sqrt(pipe.radius * pipe.radius - s * s)
                             : -1e9;
      EXPECT_DOUBLE_EQ(surface_height(scene, x, y), std::max(h, top));
      EXPECT_EQ(surface_part(scene, x, y), top > h ? SurfacePart::kPipe : SurfacePart::kBottom);
      const Vec3 n = surface_normal(scene, x, y);
      EXPECT_NEAR(n.norm(), 1.0, 1e-12);
      EXPECT_GT(n.z(), -1e-12);
      // A vertical ray hits what surface_height says is on top.
      const auto hit = intersect(scene, Vec3(x, y, 0.0), -Vec3::UnitZ(), 10.0);
      ASSERT_TRUE(hit);
      EXPECT_NEAR(hit->p_V.z(), std::max(h, top), kOnSurface);
    }
  }
}

TEST(SceneDistance, ExactOnPlaneAndPipe) {
  Scene scene = flat_scene(-2.0, Eigen::Vector2d(0.2, 0.0));
  const Vec3 on(0.5, 0.3, -2.0 + 0.2 * 0.5);
  const Vec3 n = Vec3(-0.2, 0.0, 1.0).normalized();
  EXPECT_NEAR(distance_to_surface(scene, on), 0.0, 1e-15);
  EXPECT_NEAR(distance_to_surface(scene, on + 0.07 * n), 0.07, 1e-12);
  Pipe pipe;
  pipe.p_V_axis = Vec3(0.0, 0.0, -1.0);
  pipe.heading = 0.0;  // along x
  pipe.radius = 0.1;
  scene.pipe = pipe;
  EXPECT_NEAR(distance_to_surface(scene, Vec3(3.0, 0.0, -0.85)), 0.05, 1e-12);
  EXPECT_NEAR(distance_to_surface(scene, Vec3(-2.0, 0.06, -1.0)), 0.04, 1e-12);
}

TEST(SceneDefault, SeededAndPlausible) {
  const Scene a = default_scene(1), b = default_scene(1), c = default_scene(2);
  ASSERT_TRUE(a.rough && c.rough && a.pipe);
  EXPECT_EQ(a.rough->waves[0].phase, b.rough->waves[0].phase);
  EXPECT_NE(a.rough->waves[0].phase, c.rough->waves[0].phase);
  // The vehicle hovers about 1.5 m above the bottom; the pipe rests on it 1 m ahead.
  EXPECT_NEAR(surface_height(a, 0.0, 0.0), -1.5, 0.1);
  EXPECT_NEAR(a.pipe->p_V_axis.x(), 1.0, 1e-12);
  EXPECT_NEAR(a.pipe->p_V_axis.z() - a.pipe->radius, bottom_height(a, 1.0, 0.0), 0.05);
}

}  // namespace
}  // namespace aimpath::scene
