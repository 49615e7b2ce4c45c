// An analytic seabed scene in the vehicle frame V (z up): a gently sinusoidal, optionally
// tilted bottom z = h(x, y) with a rough patch, and a pipeline (a horizontal cylinder) lying
// on it. It is the built-in demo scenario and the exact ground truth the tests compare to.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::scene {

/// One sinusoid of the bottom: amplitude · sin(k · (x, y) + phase). k in rad/m.
struct Wave {
  double amplitude = 0.0;
  Eigen::Vector2d k = Eigen::Vector2d::Zero();
  double phase = 0.0;
};

/// Extra roughness inside a disc: a sum of waves faded to zero at the rim by a raised
/// cosine window 0.5·(1 + cos(π ρ / radius)), so the bottom stays C¹ across the rim.
struct RoughPatch {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // (x, y) in V
  double radius = 0.0;
  std::vector<Wave> waves;
};

/// A pipeline: an infinite horizontal cylinder. heading is the axis direction in radians
/// about +z from +x (π/2: along y).
struct Pipe {
  Vec3 p_V_axis = Vec3::Zero();  // a point on the axis
  double heading = 0.0;
  double radius = 0.15;

  Vec3 axis_direction() const;
};

/// The scene: bottom h(x, y) = z0 + slope · (x, y) + Σ waves + rough patch, plus a pipe.
struct Scene {
  double z0 = -1.5;
  Eigen::Vector2d slope = Eigen::Vector2d::Zero();  // (∂h/∂x, ∂h/∂y) of the tilt
  std::vector<Wave> waves;
  std::optional<RoughPatch> rough;
  std::optional<Pipe> pipe;
};

/// Which part of the scene a point belongs to.
enum class SurfacePart : std::uint8_t { kNone, kBottom, kPipe, kOutlier };

/// The built-in scenario: bottom 1.5 m below the vehicle, tilted ~2°, waves of 3 cm and
/// metres of wavelength, a rough patch of radius 0.45 m (its waves drawn from seed), and
/// a pipe of radius 0.15 m along y, 1 m ahead, resting 2 cm deep in the bottom at y = 0.
Scene default_scene(std::uint64_t seed = 1);

/// Bottom height h(x, y) and its gradient (∂h/∂x, ∂h/∂y); the pipe is ignored.
double bottom_height(const Scene& scene, double x, double y);
Eigen::Vector2d bottom_gradient(const Scene& scene, double x, double y);

/// An upper bound on |∇h| over the whole plane; it bounds how fast a ray can approach
/// the bottom, so that marching with steps f / bound never steps over it.
double bottom_slope_bound(const Scene& scene);

/// Height of the upper surface seen from above: max(h, top of the pipe) at (x, y).
double surface_height(const Scene& scene, double x, double y);

/// Unit outward (upward-facing) normal of the upper surface at (x, y): the pipe's radial
/// direction where the pipe is on top, else normalize(−∂h/∂x, −∂h/∂y, 1).
Vec3 surface_normal(const Scene& scene, double x, double y);

/// Which part is on top at (x, y): kPipe or kBottom.
SurfacePart surface_part(const Scene& scene, double x, double y);

/// A ray's first hit on the scene.
struct SceneHit {
  double t = 0.0;             // origin + t·direction, t in units of |direction|
  Vec3 p_V = Vec3::Zero();
  Vec3 n_V = Vec3::UnitZ();   // unit outward normal, facing the side the ray came from
  SurfacePart part = SurfacePart::kNone;
};

/// First hit of origin + t·direction, t in [0, t_max], on the pipe (analytic, entering
/// hits only) or the bottom (Lipschitz-safe marching + bisection to ~1e-13 m). Returns
/// nullopt on a miss, for a zero direction, or when the origin is under the bottom or in
/// the pipe. A non-finite t_max is clamped to 1000 |direction|.
std::optional<SceneHit> intersect(const Scene& scene, const Vec3& origin,
                                  const Vec3& direction, double t_max);

/// Distance from p_V to the scene surface: the smaller of the exact distance to the pipe's
/// cylinder and the first-order distance to the bottom |z − h| / sqrt(1 + |∇h|²) (exact
/// for a plane, within O(curvature · distance²) otherwise).
double distance_to_surface(const Scene& scene, const Vec3& p_V);

}  // namespace aimpath::scene
