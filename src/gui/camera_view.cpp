#include "aimpath/gui/camera_view.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "aimpath/path/targets.hpp"

namespace aimpath::gui {
namespace {

double focal_pixels(const CameraIntrinsics& intrinsics) {
  return 0.5 * intrinsics.width / std::tan(0.5 * intrinsics.hfov_deg * std::numbers::pi / 180.0);
}

}  // namespace

CameraAxes camera_axes(const CameraPose& pose) {
  CameraAxes axes;
  axes.forward = path::pan_tilt_direction_deg(pose.pan_deg, pose.tilt_deg);
  // forward × z normalised, written so that it stays defined looking straight down.
  const double p = pose.pan_deg * std::numbers::pi / 180.0;
  axes.right = Vec3(std::sin(p), -std::cos(p), 0.0);
  axes.down = axes.forward.cross(axes.right);
  return axes;
}

raycast::Ray pixel_ray(const CameraPose& pose, const CameraIntrinsics& intrinsics, double x, double y) {
  const CameraAxes axes = camera_axes(pose);
  const double f = focal_pixels(intrinsics);
  raycast::Ray ray;
  ray.origin = pose.position_V;
  ray.direction = (axes.forward + (x - 0.5 * intrinsics.width) / f * axes.right +
                   (y - 0.5 * intrinsics.height) / f * axes.down)
                      .normalized();
  return ray;
}

std::optional<Eigen::Vector2d> project(const CameraPose& pose, const CameraIntrinsics& intrinsics,
                                       const Vec3& p_V) {
  const CameraAxes axes = camera_axes(pose);
  const Vec3 d = p_V - pose.position_V;
  const double depth = d.dot(axes.forward);
  if (depth <= 1e-9) return std::nullopt;
  const double f = focal_pixels(intrinsics);
  return Eigen::Vector2d(0.5 * intrinsics.width + f * d.dot(axes.right) / depth,
                         0.5 * intrinsics.height + f * d.dot(axes.down) / depth);
}

Vec3f height_colour(double z, double z_min, double z_max) {
  const double span = z_max - z_min;
  const float h = span > 0.0 ? static_cast<float>(std::clamp((z - z_min) / span, 0.0, 1.0)) : 0.5f;
  const Vec3f deep(0.10f, 0.25f, 0.55f), mid(0.20f, 0.60f, 0.45f), high(0.90f, 0.82f, 0.55f);
  return h < 0.5f ? Vec3f(deep + (mid - deep) * (2.0f * h)) : Vec3f(mid + (high - mid) * (2.0f * h - 1.0f));
}

CameraImage render_camera(const raycast::Bvh& bvh, const TriangleMesh& mesh, const CameraPose& pose,
                          const CameraIntrinsics& intrinsics, double z_min, double z_max,
                          int threads) {
  CameraImage image;
  image.width = intrinsics.width;
  image.height = intrinsics.height;
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  std::vector<raycast::Ray> rays(n);
  for (int r = 0; r < image.height; ++r)
    for (int c = 0; c < image.width; ++c)
      rays[static_cast<std::size_t>(r) * image.width + c] = pixel_ray(pose, intrinsics, c + 0.5, r + 0.5);
  std::vector<std::optional<raycast::Hit>> hits(n);
  bvh.first_hits(rays, hits, threads);
  image.rgb.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* px = &image.rgb[3 * i];
    if (!hits[i]) {
      std::copy(kWaterRgb, kWaterRgb + 3, px);
      continue;
    }
    const Face& face = mesh.faces[hits[i]->triangle];
    const Vec3 normal = (mesh.vertices[face[1]] - mesh.vertices[face[0]])
                            .cross(mesh.vertices[face[2]] - mesh.vertices[face[0]])
                            .normalized();
    const double facing = 0.25 + 0.75 * std::abs(normal.dot(rays[i].direction));
    const Vec3f colour = height_colour(hits[i]->point.z(), z_min, z_max) * static_cast<float>(facing);
    for (int k = 0; k < 3; ++k)
      px[k] = static_cast<std::uint8_t>(std::clamp(colour[k] * 255.0f + 0.5f, 0.0f, 255.0f));
  }
  return image;
}

}  // namespace aimpath::gui
