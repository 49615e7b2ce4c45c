// The measured surface as the planner sees it: an immutable triangle mesh with its BVH,
// adjacency and outward normals, built once and then only read (MuJoCo mjModel style),
// so any number of threads may share it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "aimpath/cloud/normals.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/vertical_grid.hpp"
#include "aimpath/raycast/ray.hpp"
#include "aimpath/surface/mesh_result.hpp"
#include "aimpath/surface/topology.hpp"

namespace aimpath::path {

/// Which normal gives the tool's approach on a mesh: the normal of the triangle the point
/// lies on (the paper, §4), the mesh's vertex normals interpolated at the point (kSmooth),
/// or the normals estimated from the scan at the tool's scale (cloud/normals.hpp) at the
/// vertices, interpolated at the point (kSurface: on a noisy scan the face normals are
/// the noise's). On a mesh without measurable noise (MeshSurface::noise_free) kSurface
/// takes the faces' normals blended across smooth edges only (corner_normals).
enum class Orientation { kFace, kSmooth, kSurface };

/// A mesh has no measurable noise when the median, over its vertices, of how far the
/// vertices around one lie off the plane of its faces (each group of faces within the
/// crease angle of each other taken apart, so a sharp edge is no noise), per length of
/// its edges (over every k-th vertex of a mesh of more than kFlatnessSample, k the least
/// that leaves at most that many), is at most this (float rounding of the coordinates
/// discounted): a CAD
/// model or a clean plane. A scan's noise is a few percent of its spacing or more; a
/// surface curved at 1000 spacings also passes.
inline constexpr double kNoiseFreeFlatness = 1e-3;
inline constexpr std::size_t kFlatnessSample = 100000;

/// MeshSurface::first_hit_vertical builds its vertical grid after this many rays.
inline constexpr std::size_t kVerticalGridAfter = 200000;

struct MeshSurfaceOptions {
  double weld_tolerance = 1e-9;  // metres: vertices closer than this are one vertex
  /// Estimate the scan normals (kSurface) from the mesh vertices. Off: kSurface falls
  /// back to kSmooth.
  bool estimate_normals = true;
  /// Radius (0 = automatic from spacing and noise, never below the tool footprint
  /// normals.min_radius), smoothing (normals.smooth_radius > 0 moves every vertex onto
  /// its local quadratic fit before the BVH is built), threads, edge handling.
  /// The normals are turned to the side of the mesh's oriented vertex normals.
  cloud::NormalOptions normals{};
  /// Judge first whether the mesh has measurable noise (kNoiseFreeFlatness); one that has
  /// none is used as measured: no normal estimation, no smoothing, whatever the two
  /// options above say. Off: estimate_normals and normals as given.
  bool noise_free_as_measured = true;
  /// Called with the BVH over the measured mesh (welded, cleaned and oriented; the same
  /// faces as MeshSurface::mesh) before the normals are estimated, e.g. to cast the
  /// targets' rays while it is cheap; an exception it throws ends the construction.
  std::function<void(const raycast::Bvh& measured)> check_measured = nullptr;
  /// Called after check_measured with the same tree: where the model is needed (e.g. a
  /// strip along the targets' transect, from their hits on the measured mesh). A region:
  /// the normals and the smoothing are estimated for the vertices in it only
  /// (cloud::NormalOptions::region: there they are the same, bit for bit, as with no
  /// region); the vertices outside stay as measured, with the measured faces'
  /// area-weighted normals as surface normals and zero accuracy. Null or nullopt: everywhere.
  std::function<std::optional<cloud::NormalRegion>(const raycast::Bvh& measured)> model_region = nullptr;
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
  double noise_median = 0.0;   // the scan's noise (cloud::PointNormals::scan_noise), metres
  std::size_t edge_vertices = 0;  // refitted at an edge (normal-difference rejection)
  double tool_radius = 0.0;    // the footprint the radius was kept above, metres
  /// The mesh's flatness (kNoiseFreeFlatness's measure; 0 when nothing could be measured).
  double flatness = 0.0;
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
  /// As above from a mesher's result, the same surface bit for bit, sooner: with a
  /// min_separation above options.weld_tolerance the weld (which would merge nothing) is
  /// skipped, and its topology, when it has one, is taken as the surface's where
  /// preparing the mesh dropped no face (else built as above).
  explicit MeshSurface(surface::MeshResult meshed, const MeshSurfaceOptions& options = {});

  TriangleMesh mesh;                 // p_V; faces CCW seen from the outward side
  raycast::Bvh bvh;                  // over mesh.faces (same face indices)
  /// The first hit of a vertical ray (direction (0, 0, ±k)), equal to bvh.first_hit's:
  /// by the BVH for the first kVerticalGridAfter such rays, then by a vertical grid over
  /// the same faces built then (thread-safe; ~3× the BVH's rays per second, but its
  /// build costs as many BVH rays). Throws as raycast::VerticalGrid::first_hit.
  std::optional<raycast::Hit> first_hit_vertical(const raycast::Ray& ray) const;
  surface::MeshTopology topology;    // neighbour[f][e] across edge e of face f
  std::vector<Vec3> face_normals;    // unit, outward (sensor side), one per face
  std::vector<Vec3> surface_normals; // unit, outward, per vertex, at the tool's scale
                                     // (empty: not estimated; kSurface uses kSmooth's)
  SurfaceAccuracy accuracy;          // of the vertices, from the normal fits
  /// The vertices as measured (before normals.smooth_radius moved them), same indices
  /// as mesh.vertices and the same faces: the scan the quality report judges a path
  /// against. Empty when the vertices were not smoothed (mesh.vertices are as measured).
  std::vector<Vec3> measured_vertices;
  /// The BVH over the measured mesh when the vertices were smoothed (null otherwise: bvh
  /// is over the measured mesh): a ray that hits the scan hits the model (target_on_mesh).
  /// Built on the first call (thread-safe): bvh is the measured mesh's tree refitted to
  /// the smoothed vertices (raycast::Bvh::refit), so only a ray that misses the model
  /// needs this one.
  const raycast::Bvh* measured_bvh() const;
  /// Where the normals and the smoothing were estimated (MeshSurfaceOptions::model_region;
  /// nullopt: everywhere). Outside it the model is the mesh as measured (modelled()).
  std::optional<cloud::NormalRegion> model_region;
  double measured_shift = 0.0;       // metres: the farthest smoothing moved a vertex
  /// No measurable noise (kNoiseFreeFlatness, with noise_free_as_measured): the vertices
  /// are as measured and, for kSurface, corner_normals give the approach.
  bool noise_free = false;
  /// Per face corner (3 × faces, corner k of face f at 3 f + k; empty unless noise_free):
  /// unit, outward, the area-weighted normals of the faces around the corner's vertex
  /// within the crease angle (normals.crease_angle_deg) of the face's own: a flat face
  /// keeps its normal exactly and a sharp edge stays sharp.
  std::vector<Vec3> corner_normals;
  /// Of the vertices as measured (measured_vertices when smoothed, else mesh.vertices):
  /// the same whatever part was smoothed; mesh.vertices lie within measured_shift of it.
  Eigen::AlignedBox3d bounds;
  std::size_t faces_dropped = 0;     // degenerate faces removed from the input
  std::size_t faces_flipped = 0;     // faces re-wound to make orientation consistent

 private:
  struct Prepared;  // the cleaned, oriented mesh and its counts (surface_model.cpp)
  explicit MeshSurface(Prepared&& prepared);
  struct Lazy;  // measured_bvh() and the vertical grid, built once on demand
  std::shared_ptr<Lazy> lazy_;
};

/// How far the mesh's vertices lie off the planes of their faces, per edge length (the
/// measure of kNoiseFreeFlatness; crease_angle_deg separates the groups of faces), or 0
/// when no vertex has two faces within the crease angle. @pre faces index vertices.
double mesh_flatness(const TriangleMesh& mesh, double crease_angle_deg = 25.0);

/// The recommended preparation for planning with `orientation`: for kSurface, normals at
/// the tool's scale and the vertices smoothed over the normal radius (on the noisy test
/// scenes of tests/path/noisy_surface_test.cpp the path's RMS distance to the true surface
/// is then at most 0.6σ of the scan noise instead of ~σ, and a pipe/seabed corner stays
/// sharp);
/// for kFace and kSmooth, the paper's method, the vertices as measured and no estimation.
MeshSurfaceOptions mesh_surface_options_for(Orientation orientation);

/// Whether face `triangle`'s vertices (as measured) all lie in surface.model_region (always
/// true without one): a path on it is planned on the same model as with no region.
/// @pre triangle < surface.mesh.num_faces().
bool modelled(const MeshSurface& surface, std::uint32_t triangle);

/// Builds the shared, immutable surface from a raw mesh (see MeshSurface's constructor).
std::shared_ptr<const MeshSurface> make_mesh_surface(TriangleMesh raw,
                                                     const MeshSurfaceOptions& options = {});
/// From a mesher's result (MeshSurface's constructor from one): ask the mesher for its
/// topology (MeshOptions::compute_topology) to spare building it again.
std::shared_ptr<const MeshSurface> make_mesh_surface(surface::MeshResult meshed,
                                                     const MeshSurfaceOptions& options = {});

/// The per-vertex value interpolated at p_V on face `triangle` (barycentric, clamped to
/// the triangle), e.g. an accuracy field. @pre values.size() == mesh.num_vertices().
double interpolate_at(const MeshSurface& surface, std::uint32_t triangle, const Vec3& p_V,
                      const std::vector<double>& values);

/// Outward unit normal at point p_V on face `triangle`: the face normal (kFace) or the
/// vertex normals (kSmooth: mesh.vertex_normals; kSurface: surface_normals, or the corner
/// normals of a noise-free mesh) interpolated barycentrically at p_V and renormalised.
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
