// Bounding volume hierarchy over a triangle mesh (binned SAH build, collapsed into an
// 8-wide tree with SIMD box tests; each leaf holds its triangles' vertices inline) with a
// watertight ray–triangle test in double (Woop, Benthin, Wald 2013): a ray through a
// shared edge or vertex hits one of the adjacent triangles, never none. Built once,
// immutable, shareable between threads. The tree's layout is private to src/raycast.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "aimpath/core/default_init_allocator.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::raycast {

struct BvhOptions {
  int max_leaf_size = 4;  // triangles per leaf at most; must be in [1, 255]
  int sah_bins = 12;      // bins per axis of the binned SAH build; must be in [2, 64]
};

class Bvh {
 public:
  /// Builds over mesh.faces (the BVH keeps its own copy of the triangle data; mesh may
  /// be destroyed afterwards). Degenerate (zero-area) or non-finite triangles are never hit.
  /// Throws InputError on a face index >= mesh.vertices.size() or options out of range,
  /// and on a mesh too large for the 32-bit offsets of nodes and leaves (beyond ~2^24
  /// nodes, some 280 M triangles).
  explicit Bvh(const TriangleMesh& mesh, BvhOptions options = {});

  /// Nearest hit with t in [ray.t_min, ray.t_max], or nullopt (paper Eq. 6–13). A
  /// non-finite or zero direction never hits. At equal t (a shared edge) the lowest
  /// triangle index wins, so the result never depends on the hint. hint (optional,
  /// in/out): a triangle tried first — the paper's coherence trick (§5), its t bounding
  /// the search; on return it holds the hit triangle (unchanged on a miss).
  std::optional<Hit> first_hit(const Ray& ray, std::uint32_t* hint = nullptr) const;

  /// Every hit along the ray with t in [t_min, t_max], sorted by t (a triangle at most once).
  std::vector<Hit> all_hits(const Ray& ray) const;

  /// first_hit for each ray, on `threads` threads (0 = hardware concurrency).
  /// hits.size() must equal rays.size().
  void first_hits(std::span<const Ray> rays, std::span<std::optional<Hit>> hits,
                  int threads = 0) const;

  /// Faces nearest p first, for an exact nearest-face search: calls visit(face) for each
  /// face of every leaf whose box, grown by slack (metres, >= 0), lies nearer to p than the
  /// distance `visit` last returned (the caller's best so far; `best` before the first
  /// call), leaves in order of their boxes' distance; stops when no box is nearer. slack
  /// lets the caller's triangles stand that far outside the tree's (moved vertices).
  void visit_nearest(const Vec3& p, double slack, double best,
                     const std::function<double(std::uint32_t face)>& visit) const;

  /// The same tree over moved vertices: `mesh` has the faces the tree was built over
  /// (same indices) with vertices moved; each leaf's copy of its vertices is replaced and
  /// every box recomputed from them, bottom up, in one pass over the tree (no build).
  /// Queries then answer as on a tree built over `mesh`, except that a face left out of
  /// the build (degenerate then) stays out and a face degenerate after the move is never
  /// hit; the tree's shape is the old one's (slower if the vertices moved far). Throws
  /// InputError on a different face count or a vertex out of range or not finite (the
  /// tree is then unchanged).
  void refit(const TriangleMesh& mesh);
  /// Triangles in the tree (the mesh's faces less the degenerate ones).
  std::size_t num_triangles() const;
  /// Nodes of the 8-wide tree (0 for a tree without triangles).
  std::size_t num_nodes() const;
  /// Heap bytes held by the BVH (nodes, its copy of the triangles, the index maps).
  std::size_t memory_bytes() const;
  /// Depth of the deepest leaf (root = 0); bounded by the build (src/raycast/bvh_node.hpp).
  int depth() const { return depth_; }

  ~Bvh();
  Bvh(const Bvh&);
  Bvh(Bvh&&) noexcept;
  Bvh& operator=(const Bvh&);
  Bvh& operator=(Bvh&&) noexcept;

 private:
  friend struct BvhInternals;  // for tests and tools: src/raycast/bvh_node.hpp
  struct Node;                 // an 8-wide node: src/raycast/bvh_node.hpp
  DefaultInitVector<Node> nodes_;  // root first, depth-first
  // The leaves, each a header (first slot, count, corners as offsets) and its own vertices
  // in double: src/raycast/bvh_leaf.hpp.
  DefaultInitVector<double> leaf_data_;
  DefaultInitVector<std::uint32_t> face_ids_;      // slot (leaf order) -> mesh.faces index
  DefaultInitVector<std::uint32_t> leaf_of_face_;  // mesh.faces index -> its leaf's data
  int depth_ = 0;
};

/// The reference: the paper's linear scan over every triangle (Möller–Trumbore style
/// semantics, but with the same watertight test), for tests and as the baseline in bench.
/// hint as in Bvh::first_hit. Throws InputError on a face index out of range.
std::optional<Hit> first_hit_brute_force(const TriangleMesh& mesh, const Ray& ray,
                                         std::uint32_t* hint = nullptr);

}  // namespace aimpath::raycast
