// The quality report the operator checks before the trajectory is sent: how far each tool
// point is from the surface model and how far its approach deviates from the normal.
#pragma once

#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

struct QualityReport {
  std::vector<double> distance;   // per point, metres: |distance to the surface − standoff|
  std::vector<double> angle_rad;  // per point: angle between a and the inward surface normal
  double max_distance = 0.0;
  double mean_distance = 0.0;
  double max_angle_deg = 0.0;
  double mean_angle_deg = 0.0;
};

/// Against the plane m·p = d: distance = |m·p − d + standoff| (a tool held standoff metres
/// off the surface, on the vehicle side, scores 0); angle = ∠(a, m). Empty trajectory:
/// empty report with zero summaries. Throws InputError for a non-finite standoff.
QualityReport evaluate_quality(const Plane& plane, const Trajectory& trajectory,
                               double standoff = 0.0);

/// Against the mesh: distance = |distance to the nearest triangle − standoff|, angle =
/// ∠(a, −outward normal of that triangle at the closest point, per `orientation`).
/// The nearest triangle is found by a local search, not a scan of every face: seeds are
/// the point's own triangle, the first hits of the rays along ±a and the vertical ray at
/// (x, y); from them a walk over adjacency visits faces while they come within the best
/// distance found plus their size. Exact on a connected neighbourhood of the seeds.
QualityReport evaluate_quality(const MeshSurface& surface, const Trajectory& trajectory,
                               double standoff = 0.0,
                               Orientation orientation = Orientation::kFace);

}  // namespace aimpath::path
