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
  /// Triangles with an edge longer than this in 3D (metres, > 0) are dropped, in place of
  /// the local rule below. Unset: the local rule.
  std::optional<double> max_edge;
  /// The local rule (default): a triangle is dropped when an edge, projected on the plane
  /// perpendicular to view_V, is longer than spacing_factor × the larger local spacing s of
  /// its two ends (a gap in the sampling), or rises along view_V by more than that (a
  /// depth step, or a spike of an outlier), so that holes are decided by the sampling
  /// density around each edge, not by one length for the whole cloud. s = 1 / sqrt(local
  /// density), the density counted in the projection around the point over at least 8
  /// neighbours (a grid of about one cell per point: the smallest block of (2r + 1)²
  /// cells around the point's cell holding 8 others). Why 5: in a uniformly random
  /// (Poisson) sampling, the ratio of a Delaunay triangle's longest projected edge to that
  /// s (measured over 8M triangles, 4M points) has median 1.36, 99th percentile 2.5, one in
  /// 10^6 above 4.0, largest 4.07; 5 clears that tail with a margin of 1.2 (it falls by
  /// ~0.34 a decade: ~10^-9 of the triangles reach 5, a few hundredths of one triangle in
  /// a hole-free random sampling of 10^7 points). The rise limit is that, or 9 × the
  /// median rise of the edges if more (the scan's noise floor: 6 standard deviations of
  /// the rise that Gaussian height noise gives, so noise is never cut, however large
  /// against the spacing); it lets slopes up to 51° pass even on the longest edges (75° on
  /// the median one) and cuts an outlier more than 5 spacings (and 9 median rises) off the
  /// surface. On a hole's
  /// rim the block is half over the gap and s reads up to √2 more, so chords up to ~7
  /// spacings survive there: a disc with no samples of radius 5 spacings stays a hole
  /// whose border lies within 1.5 spacings of the true circle (within 0.9 at radius 10;
  /// centre never bridged), and a gap narrower than ~5 spacings is bridged. A dense region
  /// next to a sparse one (16:1 in density) is not torn at the seam: the larger spacing
  /// of an edge's ends decides. A lone point far from the rest is a sparse region of its
  /// own and is joined to it (remove such points first: the outlier filter). The grid's
  /// cells follow the projection plane's axes, so a cloud turned about the view may keep
  /// a sliver of its hull at the limit differently.
  double spacing_factor = 5.0;
  /// Count boundary loops (from the triangulation's own adjacency: cheap).
  bool compute_boundary_loops = true;
  /// Fill MeshResult::topology from the triangulation's adjacency (cheaper than
  /// build_topology on the result; for a caller that needs the mesh's connectivity).
  bool compute_topology = false;
  /// The mesh's area-weighted vertex normals (off: mesh.vertex_normals empty, for a caller
  /// that makes its own).
  bool compute_vertex_normals = true;
};

/// Triangulates the finite points of cloud (any cloud; NaN points skipped) by Delaunay
/// on their projection onto the plane perpendicular to view_V, then drops triangles with
/// an edge too long (over max_edge, or by the local rule) and degenerate ones (including faces seen exactly edge-on). Faces CCW seen from the sensor (normal ·
/// (−view_V) > 0). Of points sharing a projected position one is kept. Throws InputError
/// on a bad option, ProcessingError with fewer than 3 finite points, all points collinear
/// (in projection) or no triangle left.
MeshResult mesh_delaunay(const PointCloud& cloud, const DelaunayMeshOptions& options = {});

}  // namespace aimpath::surface
