// The transect mode (paper §4): between neighbouring targets the tool follows the vertical
// section of the triangulated surface, found by walking mesh adjacency from A_i to A_{i+1}.
#pragma once

#include <span>

#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::path {

struct TransectOptions {
  Orientation orientation = Orientation::kFace;  // a = −face normal (paper) or smooth
  // Where the upper surface is interrupted (a hole, the border, a fold under such as a
  // pipe's silhouette, a step onto a separate object): false = ProcessingError; true =
  // find where the upper surface resumes and join the gap with a straight bridge.
  bool bridge_gaps = false;
  double bridge_sample_step = 0.0;  // metres between vertical probes; 0 = mean edge length
};

/// Transect trajectory through the targets (paper §4). Each segment A_i→A_{i+1} is the
/// section of the mesh by the vertical plane through A_i, A_{i+1} (r_i = unit(A_iA_{i+1} ×
/// z)): edge crossings (a vertex on the plane counted once) in order along the surface,
/// walked triangle by triangle from A_i's hit triangle; A_i and A_{i+1} are the first and
/// last points (shared once between segments). a = −outward normal of the triangle
/// traversed (or smooth), n towards the next point ⟂ a, o = a × n, s, segment, triangle.
/// Throws InputError for fewer than 2 targets or a target triangle out of range;
/// ProcessingError naming the segment (1-based) for vertically aligned targets and, unless
/// bridge_gaps, where the upper surface is interrupted ("segment 2: surface interrupted at
/// (x, y, z), 0.41 m along the segment: ...").
Trajectory plan_transect(const MeshSurface& surface, std::span<const raycast::Hit> targets,
                         const TransectOptions& options = {});

/// As above, for targets given as points: each is located on the upper-most surface by a
/// vertical ray at its (x, y) (topmost_hit). Throws ProcessingError "target i: not on the
/// mesh" when there is no surface there or the hit is farther than 1e-6 m from the point.
Trajectory plan_transect(const MeshSurface& surface, std::span<const Vec3> targets_V,
                         const TransectOptions& options = {});

}  // namespace aimpath::path
