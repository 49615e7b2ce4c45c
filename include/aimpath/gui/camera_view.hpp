// The pan/tilt camera's picture when working offline: rays cast through the scan's mesh
// with the project's BVH (raycast::Bvh), no GPU. The centre of the picture looks along
// path::pan_tilt_direction, so the crosshair is where the "set target" ray goes.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::gui {

/// Where the camera is and where it looks (degrees, as path::pan_tilt_direction_deg).
struct CameraPose {
  Vec3 position_V = Vec3::Zero();
  double pan_deg = 0.0;
  double tilt_deg = 90.0;
};

/// The picture's size in pixels and horizontal field of view (square pixels).
struct CameraIntrinsics {
  int width = 320;
  int height = 240;
  double hfov_deg = 60.0;
};

/// The camera's axes in V: forward (the optical axis), right and down of the picture.
struct CameraAxes {
  Vec3 forward, right, down;
};
CameraAxes camera_axes(const CameraPose& pose);

/// The ray through picture point (x, y), in pixels from the top-left corner (pixel (c, r)
/// has its centre at (c + 0.5, r + 0.5)); (width/2, height/2) is the optical axis.
raycast::Ray pixel_ray(const CameraPose& pose, const CameraIntrinsics& intrinsics, double x, double y);

/// Where p_V appears in the picture (the inverse of pixel_ray); nullopt behind the camera.
std::optional<Eigen::Vector2d> project(const CameraPose& pose, const CameraIntrinsics& intrinsics,
                                       const Vec3& p_V);

/// An RGB picture, row-major from the top, 3 bytes per pixel.
struct CameraImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

/// Colour of a ray that hits nothing (water).
inline constexpr std::uint8_t kWaterRgb[3] = {12, 34, 56};

/// The picture: each pixel's ray cast through bvh (built over mesh); a hit shaded by the
/// face's facing the camera and its height within [z_min, z_max], a miss kWaterRgb.
/// threads as Bvh::first_hits (0 = all cores).
CameraImage render_camera(const raycast::Bvh& bvh, const TriangleMesh& mesh, const CameraPose& pose,
                          const CameraIntrinsics& intrinsics, double z_min, double z_max,
                          int threads = 0);

/// The colour of height z in [z_min, z_max] (deep blue .. green .. sand), shared with the
/// 3D view, components 0..1.
Vec3f height_colour(double z, double z_min, double z_max);

}  // namespace aimpath::gui
