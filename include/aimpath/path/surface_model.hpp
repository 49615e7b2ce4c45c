// The measured surface as the planner sees it: an immutable triangle mesh with its BVH,
// adjacency and outward normals, built once and then only read (MuJoCo mjModel style),
// so any number of threads may share it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "aimpath/cloud/normals.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/vertical_grid.hpp"
#include "aimpath/raycast/ray.hpp"
#include "aimpath/surface/topology.hpp"

namespace aimpath::path {

/// Which normal gives the tool's approach on a mesh: the normal of the triangle the point
/// lies on (the paper, §4), the mesh's vertex normals interpolated at the point (kSmooth),
/// or the normals estimated from the scan at the tool's scale (cloud/normals.hpp) at the
/// vertices, interpolated at the point (kSurface: on a noisy scan the face normals are
/// the noise's).
enum class Orientation { kFace, kSmooth, kSurface };

struct MeshSurfaceOptions {
  double weld_tolerance = 1e-9;  // metres: vertices closer than this are one vertex
  /// Estimate the scan normals (kSurface) from the mesh vertices. Off: kSurface falls
  /// back to kSmooth.
  bool estimate_normals = true;
  /// Radius (0 = automatic from spacing and noise, never below the tool footprint
  /// normals.min_radius), smoothing (normals.smooth_radius > 0 moves every vertex onto
  /// its local quadratic fit before the BVH is built), threads, edge handling.
  /// The normals are turned to the side of the mesh's oriented vertex normals.
  cloud::NormalOptions normals;
};

/// How well the scan determines the surface, per vertex and in total (from the fit
/// residuals, cloud/normals.hpp). Empty vectors when the normals were not estimated.
struct SurfaceAccuracy {
  std::vector<double> noise;            // per vertex: local noise σ, metres
  std::vector<double> position_sigma;   // per vertex: 1σ of the vertex position, metres
  std::vector<double> angle_sigma_rad;  // per vertex: 1σ of the approach axis
  double radius = 0.0;         // normal fit radius used, metres
  double needed_radius = 0.0;  // what the noise and density ask for (> radius: capped)
  double smooth_radius = 0.0;  // 0: the vertices are as measured
  bool automatic_radius = false;
  double spacing = 0.0;        // metres between points (1/sqrt(density))
  double noise_median = 0.0;   // median local noise, metres
  std::size_t edge_vertices = 0;  // refitted at an edge (normal-difference rejection)
  double tool_radius = 0.0;    // the footprint the radius was kept above, metres
};

/// A prepared mesh surface. Invariants (established by the constructor): vertices welded;
/// no degenerate (zero-area or non-finite) faces; every connected component wound
/// consistently with its outward side towards the sensor (+z for an open sheet, outside
/// for a closed object); face_normals and mesh.vertex_normals unit and outward.
struct MeshSurface {
  /// Prepares `raw` (weld, drop degenerate faces, orient) and builds BVH, topology and
  /// normals. Throws InputError if no valid face remains. Input vertex normals are
  /// replaced (recomputed, area-weighted, from the oriented faces). With
  /// options.estimate_normals, the scan normals and accuracy are estimated from the
  /// vertices (and the vertices smoothed if asked); a bad normal option throws InputError.
  explicit MeshSurface(TriangleMesh raw, const MeshSurfaceOptions& options = {});

  TriangleMesh mesh;                 // p_V; faces CCW seen from the outward side
  raycast::Bvh bvh;                  // over mesh.faces (same face indices)
  raycast::VerticalGrid vertical;    // the same faces, for vertical rays (topmost_hit)
  surface::MeshTopology topology;    // neighbour[f][e] across edge e of face f
  std::vector<Vec3> face_normals;    // unit, outward (sensor side), one per face
  std::vector<Vec3> surface_normals; // unit, outward, per vertex, at the tool's scale
                                     // (empty: not estimated; kSurface uses kSmooth's)
  SurfaceAccuracy accuracy;          // of the vertices, from the normal fits
  /// The vertices as measured (before normals.smooth_radius moved them), same indices
  /// as mesh.vertices and the same faces: the scan the quality report judges a path
  /// against. Empty when the vertices were not smoothed (mesh.vertices are as measured).
  std::vector<Vec3> measured_vertices;
  double measured_shift = 0.0;       // metres: the farthest smoothing moved a vertex
  Eigen::AlignedBox3d bounds;        // of mesh.vertices
  std::size_t faces_dropped = 0;     // degenerate faces removed from the input
  std::size_t faces_flipped = 0;     // faces re-wound to make orientation consistent

 private:
  struct Prepared;  // the cleaned, oriented mesh and its counts (surface_model.cpp)
  explicit MeshSurface(Prepared&& prepared);
};

/// The recommended preparation for planning with `orientation`: for kSurface, normals at
/// the tool's scale and the vertices smoothed over the normal radius (on the noisy test
/// scenes of tests/path/noisy_surface_test.cpp the path's RMS distance to the true surface
/// is then at most 0.6σ of the scan noise instead of ~σ, and a pipe/seabed corner stays
/// sharp);
/// for kFace and kSmooth, the paper's method, the vertices as measured and no estimation.
MeshSurfaceOptions mesh_surface_options_for(Orientation orientation);

/// Builds the shared, immutable surface from a raw mesh (see MeshSurface's constructor).
std::shared_ptr<const MeshSurface> make_mesh_surface(TriangleMesh raw,
                                                     const MeshSurfaceOptions& options = {});

/// The per-vertex value interpolated at p_V on face `triangle` (barycentric, clamped to
/// the triangle), e.g. an accuracy field. @pre values.size() == mesh.num_vertices().
double interpolate_at(const MeshSurface& surface, std::uint32_t triangle, const Vec3& p_V,
                      const std::vector<double>& values);

/// Outward unit normal at point p_V on face `triangle`: the face normal (kFace) or the
/// vertex normals (kSmooth: mesh.vertex_normals; kSurface: surface_normals) interpolated
/// barycentrically at p_V and renormalised.
/// @pre triangle < surface.mesh.num_faces().
Vec3 outward_normal(const MeshSurface& surface, std::uint32_t triangle, const Vec3& p_V,
                    Orientation orientation);

/// As above at a ray hit (uses its barycentric coordinates).
Vec3 outward_normal(const MeshSurface& surface, const raycast::Hit& hit,
                    Orientation orientation);

/// The upper-most surface point at horizontal position (x, y): the first hit of a vertical
/// ray cast downwards from above the mesh's bounding box. nullopt where the mesh has no
/// surface at (x, y). Used for template projection (paper §5) and to bridge gaps.
std::optional<raycast::Hit> topmost_hit(const MeshSurface& surface, double x, double y);

/// The lowest surface point at (x, y): the first hit of a vertical ray cast upwards from
/// below the bounding box (the underside, for checks). nullopt where there is none.
std::optional<raycast::Hit> bottommost_hit(const MeshSurface& surface, double x, double y);

}  // namespace aimpath::path
