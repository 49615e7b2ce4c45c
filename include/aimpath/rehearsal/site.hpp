// The work site of a rehearsal, in the world frame W (z up, fixed to the sea floor): the
// scene stage's analytic seabed (sinusoidal, tilted bottom with a rough patch, a pipeline
// lying on it) plus rocks (spheres partly buried), fouling patches on the pipe and a flat
// sampling area. It is the exact ground truth the sensors measure and the metrics compare
// with, and it is built as geometry twice more: a height-field triangle mesh (for the
// camera's ray-cast pictures, with the project's BVH) and MuJoCo geoms (sim::SceneryGeom).
#pragma once

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/scene/scene.hpp"
#include "aimpath/sim/world.hpp"

namespace aimpath::rehearsal {

/// A rock: a sphere whose centre lies below its top by radius (partly buried).
struct Rock {
  Vec3 centre_W = Vec3::Zero();
  double radius = 0.1;
};

/// Fouling on the pipe: a stretch of its axis, [from, to] metres from the axis point along
/// the axis direction. It is drawn, and it is where the cleaning scenario works; its
/// thickness is not geometry (the tool cleans the pipe's surface).
struct FoulingPatch {
  double from = 0.0, to = 0.0;
};

/// A rectangle of the bottom, axis-aligned in W: where sediment is sampled.
struct SamplingArea {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d size = Eigen::Vector2d::Zero();  // x and y extents, metres
};

struct WorkSite {
  scene::Scene ground;  // in W
  std::vector<Rock> rocks;
  std::vector<FoulingPatch> fouling;  // on ground.pipe
  std::optional<SamplingArea> sampling;
};

/// What a point of the site's upper surface is, for pictures.
enum class SitePart { kBottom, kPipe, kFouling, kRock, kSamplingArea };

/// First hit of origin + t·direction (t in [0, t_max], in units of |direction|) on the
/// ground (scene::intersect) or a rock (entering hits only); nullopt on a miss, a zero
/// direction, or an origin inside the ground or a rock. n_V of the hit is the outward
/// normal in W.
std::optional<scene::SceneHit> intersect(const WorkSite& site, const Vec3& origin_W, const Vec3& direction_W,
                                         double t_max);

/// Distance from p_W to the site's surface: the smaller of scene::distance_to_surface and
/// the exact distance to each rock's sphere (metres; exact where the nearest part is the
/// pipe or a rock, first order in the bottom's curvature otherwise).
double distance_to_surface(const WorkSite& site, const Vec3& p_W);

/// Height of the upper surface seen from above at (x, y): ground or rock top.
double surface_height(const WorkSite& site, double x, double y);

/// The part on top at (x, y).
SitePart part_at(const WorkSite& site, double x, double y);

/// The site as a height field over [x_min, x_max] × [y_min, y_max] with vertices `spacing`
/// apart (surface_height at each; two triangles per cell, counter-clockwise seen from
/// above): the pictures' mesh. Throws InputError for an empty region, spacing <= 0, or more
/// than 4·10⁶ vertices.
TriangleMesh site_mesh(const WorkSite& site, double x_min, double x_max, double y_min, double y_max, double spacing);

/// The site as MuJoCo geoms over the same region: the bottom's plane at its height under
/// the region's centre, the pipe as a cylinder across the region, its fouling as slightly
/// thicker cylinders, the rocks as spheres, the sampling area as a thin box.
std::vector<sim::SceneryGeom> site_geoms(const WorkSite& site, double x_min, double x_max, double y_min,
                                         double y_max);

}  // namespace aimpath::rehearsal
