// Target points A_i: where the operator's camera axis meets the surface (paper §3, Eq. 2–5,
// on the fitted plane; §4, Eq. 6–13, on the triangulated surface).
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::path {

/// Below this |m·d| / |d| a camera ray counts as parallel to the plane (the intersection
/// would be further than ~1e9 times the camera height away: not a target).
inline constexpr double kParallelTolerance = 1e-9;

/// One operator indication: the camera's optical axis, P_i + t·d_i, t >= 0 (Eq. 2).
struct Indication {
  Vec3 origin_V = Vec3::Zero();      // P_i: camera position
  Vec3 direction_V = -Vec3::UnitZ();  // d_i: need not be unit
};

/// An indication given in a frame S (a scan's own frame), brought into V by X_VS: the
/// origin moved, the direction rotated (P_V = X_VS·P_S, d_V = R_VS·d_S).
Indication to_vehicle_frame(const Iso3& X_VS, const Indication& indication_S);

/// Unit camera direction for pan p (about +z from +x) and tilt t (positive downwards):
/// (cos t·cos p, cos t·sin p, −sin t). Radians.
Vec3 pan_tilt_direction(double pan_rad, double tilt_rad);

/// As pan_tilt_direction, in degrees (the operator interface's unit).
Vec3 pan_tilt_direction_deg(double pan_deg, double tilt_deg);

/// The pan and tilt, degrees, that point a camera at camera_V at p_V: the inverse of
/// pan_tilt_direction (pan = atan2(dy, dx), tilt = atan2(−dz, |(dx, dy)|) of d = p_V −
/// camera_V). Straight down is pan 0, tilt 90.
std::array<double, 2> pan_tilt_deg_towards(const Vec3& camera_V, const Vec3& p_V);

/// The indication of a camera at camera_V pointing at pan/tilt in degrees.
Indication indication_from_pan_tilt_deg(const Vec3& camera_V, double pan_deg, double tilt_deg);

/// A_i on the plane m·p = d, Eq. 3–5: t_i = −(m·P_i − d)/(m·d_i), A_i = P_i + t_i·d_i.
/// index (0-based) only names the target in messages, 1-based ("target 2: ...").
/// Throws InputError for non-finite numbers or a zero direction, ProcessingError when the
/// ray is parallel to the plane (|m·d|/|d| < kParallelTolerance) or the plane lies behind
/// the camera (t_i < 0).
Vec3 target_on_plane(const Plane& plane, const Indication& indication, std::size_t index = 0);

/// target_on_plane for every indication (index i names target i + 1).
std::vector<Vec3> targets_on_plane(const Plane& plane, std::span<const Indication> indications);

/// A_i on the mesh, Eq. 6–13: the nearest hit of the camera axis (t >= 0) with its
/// triangle and barycentrics. On a smoothed model (surface.measured_bvh set) a ray that
/// misses the model but hits the mesh as measured gives the model's point at that hit's
/// face and barycentrics (a ray that hits the scan always finds a target). Throws
/// InputError for non-finite numbers or a zero direction, ProcessingError "target
/// <index+1>: ray misses <the surface tried, its faces and extent> (camera at ...)" when
/// nothing is hit.
raycast::Hit target_on_mesh(const MeshSurface& surface, const Indication& indication,
                            std::size_t index = 0);

/// The cheap check before a surface is prepared: every indication's ray hits `measured`
/// (a BVH over the mesh as measured, MeshSurfaceOptions::check_measured). Throws as
/// target_on_mesh does, naming `surface` (e.g. "the mesh of scan.ply as measured") as
/// the surface the ray missed.
void require_targets_hit(const raycast::Bvh& measured, std::span<const Indication> indications,
                         const std::string& surface);

/// target_on_mesh for every indication (index i names target i + 1).
std::vector<raycast::Hit> targets_on_mesh(const MeshSurface& surface,
                                          std::span<const Indication> indications);

/// How far either side of the line between neighbouring targets the model is made for a
/// transect (transect_region), metres: the triangles the section crosses, the bridges'
/// probes and where the section wanders from the straight line on a steep flank.
inline constexpr double kTransectRegionMargin = 0.25;

/// Where a transect through the targets runs, for MeshSurfaceOptions::model_region: the
/// segments between the indications' hits on `measured` (in order; one target: a disc),
/// kTransectRegionMargin either side. nullopt when a ray misses (the caller says which).
std::optional<cloud::NormalRegion> transect_region(const raycast::Bvh& measured,
                                                   std::span<const Indication> indications);

}  // namespace aimpath::path
