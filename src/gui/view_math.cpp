#include "aimpath/gui/view_math.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace aimpath::gui {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double clamped_pitch(double pitch_deg) { return std::clamp(pitch_deg, -89.5, 89.5); }

Vec3 forward(const OrbitView& view) {
  const double y = view.yaw_deg * kDeg, p = clamped_pitch(view.pitch_deg) * kDeg;
  return {std::cos(p) * std::cos(y), std::cos(p) * std::sin(y), -std::sin(p)};
}

}  // namespace

Vec3 eye_position(const OrbitView& view) { return view.target_V - view.distance * forward(view); }

ViewMatrices view_matrices(const OrbitView& view, double aspect, double scene_radius) {
  ViewMatrices m;
  const Vec3 f = forward(view);
  const Vec3 s = f.cross(Vec3::UnitZ()).normalized();  // pitch is clamped: never parallel
  const Vec3 u = s.cross(f);
  const Vec3 eye = eye_position(view);
  m.view.setIdentity();
  m.view.block<1, 3>(0, 0) = s.transpose();
  m.view.block<1, 3>(1, 0) = u.transpose();
  m.view.block<1, 3>(2, 0) = -f.transpose();
  m.view(0, 3) = -s.dot(eye);
  m.view(1, 3) = -u.dot(eye);
  m.view(2, 3) = f.dot(eye);

  const double radius = std::max(scene_radius, 1e-3);
  const double far_plane = view.distance + 4.0 * radius;
  const double near_plane = std::max(1e-3 * far_plane, std::max(view.distance - 4.0 * radius, 0.01));
  const double t = 1.0 / std::tan(0.5 * view.fovy_deg * kDeg);
  m.projection.setZero();
  m.projection(0, 0) = t / aspect;
  m.projection(1, 1) = t;
  m.projection(2, 2) = -(far_plane + near_plane) / (far_plane - near_plane);
  m.projection(2, 3) = -2.0 * far_plane * near_plane / (far_plane - near_plane);
  m.projection(3, 2) = -1.0;
  return m;
}

std::optional<Eigen::Vector2d> project_to_pixel(const ViewMatrices& m, const Vec3& p_V, int width,
                                                int height) {
  const Eigen::Vector4d clip = m.projection * m.view * p_V.homogeneous();
  if (clip.w() <= 0.0) return std::nullopt;
  const double x = clip.x() / clip.w(), y = clip.y() / clip.w();
  return Eigen::Vector2d(0.5 * (x + 1.0) * width, 0.5 * (1.0 - y) * height);
}

OrbitView preset_view(ViewPreset preset, const Eigen::AlignedBox3d& bounds, const Vec3& camera_V,
                      double pan_deg, double tilt_deg) {
  OrbitView view;
  const Vec3 centre = bounds.isEmpty() ? Vec3(Vec3::Zero()) : Vec3(bounds.center());
  const double radius = bounds.isEmpty() ? 1.0 : std::max(0.5 * bounds.diagonal().norm(), 0.05);
  const double distance = radius / std::tan(0.5 * view.fovy_deg * kDeg) * 1.05;
  switch (preset) {
    case ViewPreset::kTop:
      view = {centre, distance, 0.0, 89.5, view.fovy_deg};
      break;
    case ViewPreset::kSide:
      view = {centre, distance, 90.0, 5.0, view.fovy_deg};
      break;
    case ViewPreset::kFromCamera: {
      const double d = std::max((centre - camera_V).norm(), 0.5);
      view.yaw_deg = pan_deg;
      view.pitch_deg = tilt_deg;
      view.distance = d;
      view.target_V = camera_V;
      view.target_V = camera_V + d * forward(view);
      view.fovy_deg = 60.0;
      break;
    }
  }
  return view;
}

void orbit(OrbitView& view, double dx, double dy) {
  view.yaw_deg -= 0.3 * dx;
  view.pitch_deg = clamped_pitch(view.pitch_deg + 0.3 * dy);
}

void pan(OrbitView& view, double dx, double dy, int viewport_height) {
  const Vec3 f = forward(view);
  const Vec3 s = f.cross(Vec3::UnitZ()).normalized();
  const Vec3 u = s.cross(f);
  const double metres_per_pixel =
      2.0 * view.distance * std::tan(0.5 * view.fovy_deg * kDeg) / std::max(viewport_height, 1);
  view.target_V += metres_per_pixel * (-dx * s + dy * u);
}

void zoom(OrbitView& view, double factor) {
  if (factor > 0.0) view.distance = std::clamp(view.distance * factor, 0.01, 1e4);
}

}  // namespace aimpath::gui
