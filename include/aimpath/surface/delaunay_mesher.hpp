// Meshing an unorganized cloud by 2.5D Delaunay triangulation (our own triangulator on
// flat arrays, exact predicates with CGAL's as the fallback) in the plane perpendicular to
// the sensor's viewing direction.
#pragma once

#include <optional>

#include "aimpath/core/types.hpp"
#include "aimpath/surface/mesh_result.hpp"

namespace aimpath::surface {

struct DelaunayMeshOptions {
  /// Direction the sensor looks along (any length > 0). Default: down (a sonar or a
  /// camera above the seabed); a camera optical frame looks along +z.
  Vec3 view_V = -Vec3::UnitZ();
  /// Triangles with an edge longer than this (metres, > 0) are dropped so holes and gaps
  /// stay holes. Default: max_edge_factor × the median edge length of the triangulation.
  std::optional<double> max_edge;
  /// Default max_edge in median edges: 3 bridges the spread of a jittered grid's edges
  /// (its diagonals are ~1.4 median) and cuts gaps of ~3 point spacings or more.
  double max_edge_factor = 3.0;
  /// Count boundary loops (from the triangulation's own adjacency: cheap).
  bool compute_boundary_loops = true;
};

/// Triangulates the finite points of cloud (any cloud; NaN points skipped) by Delaunay
/// on their projection onto the plane perpendicular to view_V, then drops triangles with
/// an edge over max_edge and degenerate ones (including faces seen exactly edge-on). Faces CCW seen from the sensor (normal ·
/// (−view_V) > 0). Of points sharing a projected position one is kept. Throws InputError
/// on a bad option, ProcessingError with fewer than 3 finite points, all points collinear
/// (in projection) or no triangle left.
MeshResult mesh_delaunay(const PointCloud& cloud, const DelaunayMeshOptions& options = {});

}  // namespace aimpath::surface
