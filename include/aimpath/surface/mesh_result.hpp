// What a mesher returns: the mesh, where its vertices came from, and what was dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include <optional>

#include "aimpath/core/types.hpp"
#include "aimpath/surface/topology.hpp"

namespace aimpath::surface {

enum class MeshMethod { kAuto, kOrganized, kDelaunay };

/// "auto", "organized" or "delaunay".
std::string_view to_string(MeshMethod method);

/// Counts describing one meshing run. points_in = points_used + points_dropped.
struct MeshStats {
  std::size_t points_in = 0;
  std::size_t points_used = 0;       // input points that became mesh vertices
  std::size_t points_dropped = 0;    // invalid + outliers + downsampled + unconnected
  std::size_t points_invalid = 0;    // NaN / infinite (organized: also at the sensor origin)
  std::size_t points_outliers = 0;   // removed by statistical outlier removal
  std::size_t points_downsampled = 0;  // merged away by voxel downsampling
  std::size_t triangles = 0;
  std::size_t dropped_degenerate = 0;  // zero area, repeated index, NaN vertex
  std::size_t dropped_long_edges = 0;  // an edge longer than max_edge / across a depth step
  std::size_t boundary_loops = 0;
  double max_edge = 0.0;  // metres, the global limit applied (0 = none)
  double spacing_factor = 0.0;  // Delaunay's local rule: edges up to this × local spacing (0 = not applied)
  MeshMethod method = MeshMethod::kAuto;  // the method that ran (never kAuto)
};

/// A mesh (faces CCW seen from the sensor, unit vertex normals on the sensor side unless
/// the Delaunay mesher was told not to make them) and,
/// per vertex, the index of the input point it is (vertices are input points, unmoved,
/// unless the cloud was voxel-downsampled first).
struct MeshResult {
  TriangleMesh mesh;
  std::vector<std::uint32_t> source_index;
  MeshStats stats;
  /// build_topology(mesh)'s result, made from the triangulation's own adjacency, when it
  /// was asked for (DelaunayMeshOptions::compute_topology; nullopt otherwise).
  std::optional<MeshTopology> topology;
  /// A lower bound on the distance between any two vertices, metres (0: not known): a
  /// weld at a smaller tolerance merges nothing (weld_vertices). The Delaunay mesher's
  /// with the default view: the shortest projected edge of the triangulation (a point's
  /// nearest neighbour is joined to it by a Delaunay edge, and the 3D distance is at least
  /// the projected one), less a relative 10⁻⁹ for rounding.
  double min_separation = 0.0;
};

}  // namespace aimpath::surface
