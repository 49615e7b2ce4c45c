// The 3D view's camera as pure math (no GL): an orbit camera about a target point, its
// view and projection matrices, and where a point lands in the viewport. The renderer
// draws with exactly these matrices, so a test can project a point as the screen shows it.
#pragma once

#include <optional>

#include "aimpath/core/types.hpp"

namespace aimpath::gui {

/// An orbit camera: the eye looks at target from distance along the direction given by
/// yaw (about +z from +x) and pitch (positive downwards), both degrees, as the pan/tilt
/// camera does (path::pan_tilt_direction).
struct OrbitView {
  Vec3 target_V = Vec3::Zero();
  double distance = 3.0;    // metres, > 0
  double yaw_deg = 30.0;
  double pitch_deg = 40.0;  // clamped to [-89.5, 89.5] when the matrices are made
  double fovy_deg = 45.0;
};

enum class ViewPreset { kTop, kSide, kFromCamera };

/// World (V) to eye, and eye to clip (OpenGL conventions: right-handed eye, depth -1..1).
struct ViewMatrices {
  Mat4 view = Mat4::Identity();
  Mat4 projection = Mat4::Identity();
};

/// The eye position of view.
Vec3 eye_position(const OrbitView& view);

/// The matrices of view for a viewport of aspect width/height (> 0); near and far planes
/// enclose a scene of radius scene_radius around the target.
ViewMatrices view_matrices(const OrbitView& view, double aspect, double scene_radius);

/// Where p_V lands in a width × height viewport, in pixels from its top-left corner (x
/// right, y down; a pixel's centre at +0.5); nullopt when p_V is behind the eye.
std::optional<Eigen::Vector2d> project_to_pixel(const ViewMatrices& m, const Vec3& p_V, int width,
                                                int height);

/// A preset framing bounds: from above, from the side (looking along +y), or from the
/// pan/tilt camera at camera_V along its axis (yaw = pan, pitch = tilt).
OrbitView preset_view(ViewPreset preset, const Eigen::AlignedBox3d& bounds, const Vec3& camera_V,
                      double pan_deg, double tilt_deg);

/// Mouse interaction, in pixels of a viewport of height viewport_height: orbit turns the
/// view (0.3 deg per pixel), pan moves the target in the view plane, zoom scales the
/// distance by factor (> 0).
void orbit(OrbitView& view, double dx, double dy);
void pan(OrbitView& view, double dx, double dy, int viewport_height);
void zoom(OrbitView& view, double factor);

}  // namespace aimpath::gui
