// Front door of meshing (paper §4): an organized cloud by its grid, any other by 2.5D
// Delaunay; the result's faces face the sensor and its stats say what was dropped.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

#include "aimpath/core/types.hpp"
#include "aimpath/surface/delaunay_mesher.hpp"
#include "aimpath/surface/mesh_result.hpp"
#include "aimpath/surface/organized_mesher.hpp"

namespace aimpath::surface {

struct MeshOptions {
  /// kAuto: organized if cloud.organized(), else Delaunay.
  MeshMethod method = MeshMethod::kAuto;
  /// Longest edge kept, metres (> 0). Delaunay default: none, the local rule
  /// (spacing_factor, see DelaunayMeshOptions); organized default: none (the
  /// depth-discontinuity test does the cutting).
  std::optional<double> max_edge;
  /// Delaunay: direction the sensor looks along (default down).
  Vec3 view_V = -Vec3::UnitZ();
  /// Delaunay's local rule: edges up to this × the local spacing (DelaunayMeshOptions).
  double spacing_factor = 5.0;
  /// Organized: sensor origin (unset: the cloud's sensor_V, where its file put it) and
  /// depth-discontinuity factor (see OrganizedMeshOptions).
  std::optional<Vec3> p_VS;
  double discontinuity_k = 5.0;
  bool compute_boundary_loops = true;
  /// Delaunay: MeshResult::topology from the triangulation (DelaunayMeshOptions); the
  /// organized mesher leaves it unset.
  bool compute_topology = false;
  /// Delaunay: off leaves mesh.vertex_normals empty (DelaunayMeshOptions).
  bool compute_vertex_normals = true;
  /// Optional clean-up before meshing (cloud stage). Voxel downsampling (cube edge,
  /// metres, > 0) makes the cloud unorganized, so kAuto then means Delaunay.
  std::optional<double> voxel_size;
  /// Statistical outlier removal with outlier_k neighbours (0 = off) and std_ratio.
  std::size_t outlier_k = 0;
  double outlier_std_ratio = 1.0;
};

/// Meshes cloud with the chosen method after the optional outlier removal and voxel
/// downsampling (see mesh_organized, mesh_delaunay for what each does and throws).
/// source_index then indexes the cleaned cloud, not the input (identical without
/// clean-up). Throws InputError for kOrganized on an unorganized cloud or with
/// voxel_size, and for a bad option value (named as its CLI flag).
MeshResult build_mesh(const PointCloud& cloud, const MeshOptions& options = {});

/// As above, for a cloud read from source: its InputError and ProcessingError messages
/// begin with "source: ".
MeshResult build_mesh(const PointCloud& cloud, const MeshOptions& options, std::string_view source);

/// Parses "auto" | "organized" | "delaunay"; throws InputError naming --method.
MeshMethod parse_mesh_method(std::string_view text);

}  // namespace aimpath::surface
