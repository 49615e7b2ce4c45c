// A picture of a trajectory for the operator to check before it is sent (paper §6: "rapid
// testing of the accuracy of overlaying the planned trajectories on the surface"): a top
// view (surface shaded by height with a colour legend, targets numbered, the path, a scale
// bar, the vehicle axes x forward / y left) and the section profile (z against arc length
// s, with the surface under the path). Plain SVG 1.1 text.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "aimpath/core/types.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

struct SvgOptions {
  int width_px = 960;                 // picture width; heights follow the data's aspect
  std::string title;                  // caption; "" = mode and point count
  std::size_t max_triangles = 20000;  // drawn in the top view at most (a regular subset beyond)
};

/// The picture over a mesh: triangles near the path shaded by mean height; the profile's
/// surface line from vertical rays (topmost_hit) under the path. Never throws for an empty
/// trajectory (the picture then says so).
std::string trajectory_svg(const Trajectory& trajectory, const MeshSurface& surface,
                           const SvgOptions& options = {});

/// The picture over the plane m·p = d: its footprint around the path shaded by height.
std::string trajectory_svg(const Trajectory& trajectory, const Plane& plane,
                           const SvgOptions& options = {});

/// Writes one of the pictures above with write_file_atomic. Throws IoError.
void write_svg(const std::filesystem::path& path, const std::string& svg);

}  // namespace aimpath::path
