// A picture of a trajectory for the operator to check before it is sent (paper §6: "rapid
// testing of the accuracy of overlaying the planned trajectories on the surface"). Plain
// SVG 1.1 text with two views and a legend:
// - top view: the surface shaded by height (a sparse mesh as its triangles, a dense one and
//   a plane as a height raster, an embedded PNG, one vertical ray per raster cell), a
//   colour bar for z, the path (bridges dashed; coloured by reach when an arm is known),
//   the numbered targets, a scale bar, the vehicle axes x forward / y left;
// - section profile in the path's vertical plane: z against the horizontal distance h
//   travelled along the path (so a vertical wall is drawn vertical), the surface under the
//   path from vertical rays, where there is none (a hidden flank, a hole) hatched, the
//   targets, and the tool's approach axis a as short arrows at intervals.
// Labels are placed greedily so that no two overlap.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

/// Which trajectory points an arm reaches (the arm stage's check_reach, given here as plain
/// data so that the picture needs no arm).
struct SvgReach {
  std::string arm;               // named in the legend, e.g. "paper_5dof"
  std::vector<bool> reachable;   // one per trajectory point
};

struct SvgOptions {
  int width_px = 960;                 // picture width; heights follow the data's aspect
  std::string title;                  // caption; "" = mode and point count
  std::size_t max_triangles = 1500;   // a mesh with at most this many triangles in view is
                                      // drawn as triangles; a denser one as a height raster
  int raster_cell_px = 3;             // height raster: picture pixels per cell (>= 1)
  std::size_t approach_every = 0;     // an approach arrow at points 0, k, 2k, ...; 0 = about
                                      // one per 40 px of the profile
  std::optional<SvgReach> reach;      // colours the path by reach when set
};

/// The picture over a mesh: the profile's surface line from vertical rays (topmost_hit)
/// under the path. Never throws for an empty trajectory (the picture then says so). Throws
/// InputError if options.reach is set with another count than the trajectory's points.
std::string trajectory_svg(const Trajectory& trajectory, const MeshSurface& surface,
                           const SvgOptions& options = {});

/// The picture over the plane m·p = d: its footprint around the path shaded by height.
std::string trajectory_svg(const Trajectory& trajectory, const Plane& plane,
                           const SvgOptions& options = {});

/// The picture of the path alone (no surface known, e.g. a TRAJ.json read back).
std::string trajectory_svg(const Trajectory& trajectory, const SvgOptions& options = {});

/// Writes one of the pictures above with write_file_atomic. Throws IoError.
void write_svg(const std::filesystem::path& path, const std::string& svg);

}  // namespace aimpath::path
