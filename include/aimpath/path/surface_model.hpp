// The measured surface as the planner sees it: an immutable triangle mesh with its BVH,
// adjacency and outward normals, built once and shared (MuJoCo mjModel style) by the
// planner, the GUI and the simulator threads.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/ray.hpp"
#include "aimpath/surface/topology.hpp"

namespace aimpath::path {

/// Which normal gives the tool's approach on a mesh: the normal of the triangle the point
/// lies on (the paper, §4), or the vertex normals interpolated at the point.
enum class Orientation { kFace, kSmooth };

struct MeshSurfaceOptions {
  double weld_tolerance = 1e-9;  // metres: vertices closer than this are one vertex
};

/// A prepared mesh surface. Invariants (established by the constructor): vertices welded;
/// no degenerate (zero-area or non-finite) faces; every connected component wound
/// consistently with its outward side towards the sensor (+z for an open sheet, outside
/// for a closed object); face_normals and mesh.vertex_normals unit and outward.
struct MeshSurface {
  /// Prepares `raw` (weld, drop degenerate faces, orient) and builds BVH, topology and
  /// normals. Throws InputError if no valid face remains. Input vertex normals are
  /// replaced (recomputed, area-weighted, from the oriented faces).
  explicit MeshSurface(TriangleMesh raw, const MeshSurfaceOptions& options = {});

  TriangleMesh mesh;                 // p_V; faces CCW seen from the outward side
  raycast::Bvh bvh;                  // over mesh.faces (same face indices)
  surface::MeshTopology topology;    // neighbour[f][e] across edge e of face f
  std::vector<Vec3> face_normals;    // unit, outward (sensor side), one per face
  Eigen::AlignedBox3d bounds;        // of mesh.vertices
  std::size_t faces_dropped = 0;     // degenerate faces removed from the input
  std::size_t faces_flipped = 0;     // faces re-wound to make orientation consistent

 private:
  struct Prepared;  // the cleaned, oriented mesh and its counts (surface_model.cpp)
  explicit MeshSurface(Prepared&& prepared);
};

/// Builds the shared, immutable surface from a raw mesh (see MeshSurface's constructor).
std::shared_ptr<const MeshSurface> make_mesh_surface(TriangleMesh raw,
                                                     const MeshSurfaceOptions& options = {});

/// Outward unit normal at point p_V on face `triangle`: the face normal (kFace) or the
/// vertex normals interpolated barycentrically at p_V and renormalised (kSmooth).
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
