// Meshing an organized cloud (a range image: sonar beams × pings, an organized PCD) by
// its grid connectivity, as PCL's OrganizedFastMesh does: two triangles per grid cell.
#pragma once

#include <optional>

#include "aimpath/core/types.hpp"
#include "aimpath/surface/mesh_result.hpp"

namespace aimpath::surface {

struct OrganizedMeshOptions {
  /// Sensor origin: ranges are measured from it and faces are turned to face it.
  Vec3 p_VS = Vec3::Zero();
  /// Depth-discontinuity test: edge a–b is cut when |r_a − r_b| > k · min(r_a, r_b) · θ_ab,
  /// θ_ab the angle between the two rays (≈ the angular step for grid neighbours). On a
  /// smooth surface |Δr| ≈ r·θ·tan(incidence), so k = 5 keeps surfaces seen up to ~79°
  /// from their normal and cuts jumps from one object to another.
  double discontinuity_k = 5.0;
  /// Absolute limit on an edge's length, metres (> 0); none by default.
  std::optional<double> max_edge;
  /// Count boundary loops (builds the mesh topology: the bulk of the time on big grids).
  bool compute_boundary_loops = true;
};

/// Meshes an organized cloud: in each grid cell the two triangles on the shorter
/// diagonal (the three valid corners' triangle when one is NaN), keeping a triangle only
/// if its three points are finite and no edge crosses a depth discontinuity. Faces CCW
/// seen from p_VS; degenerate triangles removed and counted; NaN points never used.
/// Throws InputError on a non-organized cloud, width × height != size or a bad option,
/// ProcessingError when fewer than 3 points are valid or no triangle survives.
MeshResult mesh_organized(const PointCloud& cloud, const OrganizedMeshOptions& options = {});

/// The same into result, reusing its vectors' capacity: a stream of pings meshed into one
/// MeshResult allocates nothing once warm. result is cleared first; on a throw it is left
/// with an empty mesh. The scratch memory is two grid rows.
void mesh_organized(const PointCloud& cloud, const OrganizedMeshOptions& options, MeshResult& result);

}  // namespace aimpath::surface
