// Bounding volume hierarchy over a triangle mesh (binned SAH build, collapsed into an
// 8-wide tree with SIMD box tests; each leaf holds its triangles' vertices inline) with a
// watertight ray–triangle test in double (Woop, Benthin, Wald 2013): a ray through a
// shared edge or vertex hits one of the adjacent triangles, never none. Built once,
// immutable, shareable between threads.
#pragma once

#include <array>
#include <cstdint>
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

  /// Triangles in the tree (the mesh's faces less the degenerate ones).
  std::size_t num_triangles() const;
  /// Nodes of the 8-wide tree (0 for a tree without triangles).
  std::size_t num_nodes() const;
  /// Heap bytes held by the BVH (nodes, its copy of the triangles, the index maps).
  std::size_t memory_bytes() const;
  /// Depth of the deepest leaf (root = 0); bounded by the build, see bvh.cpp.
  int depth() const { return depth_; }

  /// Children per node.
  static constexpr int kWidth = 8;
  /// An 8-wide node of 256 bytes (layout in bvh.cpp): the float boxes of up to eight
  /// children, rounded outwards, as bounds[k][c] with k = lo x, y, z, hi x, y, z and c the
  /// child. count[c] == 0: child[c] is an inner node, as its byte offset from the root
  /// (its index in nodes() times sizeof(Node), see inner_child: the traversal then adds
  /// it without a shift; the root is node 0, nodes depth-first, a child after its parent);
  /// count[c] > 0: child[c] is a leaf of
  /// count[c] triangles whose data start at child[c] (see leaf_faces); child[c] == kEmpty:
  /// no child (its box is empty, lo = +inf, hi = -inf).
  struct alignas(64) Node {
    float bounds[6][kWidth];
    std::uint32_t child[kWidth];
    std::uint8_t count[kWidth];
    std::uint32_t pad[6];
  };
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  /// The nodes, root first, depth-first (for tests and tools that draw the tree).
  std::span<const Node> nodes() const { return nodes_; }
  /// The index in nodes() of inner child c of node (count[c] == 0, child[c] != kEmpty).
  static std::size_t inner_child(const Node& node, int c) { return node.child[c] / sizeof(Node); }
  /// The mesh.faces indices of the triangles of leaf child c of node, one of nodes(),
  /// for tests and tools; only for a leaf child (node.count[c] > 0; else undefined).
  std::span<const std::uint32_t> leaf_faces(const Node& node, int c) const;

 private:
  DefaultInitVector<Node> nodes_;
  // The leaves, each a header (first slot, count, local vertex indices) and its own
  // vertices in double: layout in bvh.cpp.
  DefaultInitVector<double> leaf_data_;
  DefaultInitVector<std::uint32_t> face_ids_;      // slot (leaf order) -> mesh.faces index
  DefaultInitVector<std::uint32_t> leaf_of_face_;  // mesh.faces index -> its leaf's data
  int depth_ = 0;
};

namespace detail {

/// The instruction set of the BVH's box test: plain C++, SSE (two 4-lane halves of a
/// node, the x86-64 baseline), AVX2 (8 lanes at once) or AVX-512 (AVX-512F/VL/BW/DQ: the
/// AVX2 box test, and the leaf's corners picked out of whole vertices by permutes, without
/// gathers); the widest the CPU has is chosen at run time. All cull the same boxes and
/// make the same double operations, so hits never depend on it.
enum class BvhIsa { kScalar, kSse, kAvx2, kAvx512 };

/// For tests and benchmarks: uses isa from now on in every Bvh (set it with no rays in
/// flight). Returns false, changing nothing, when this CPU or build lacks it (AVX2 needs
/// x86-64, GCC, and a CPU with AVX2 and FMA; AVX-512 these and AVX-512F/VL/BW/DQ).
bool force_bvh_isa(BvhIsa isa);
/// The box test in use, and the one chosen at start-up.
BvhIsa bvh_isa();
BvhIsa best_bvh_isa();

}  // namespace detail

/// The reference: the paper's linear scan over every triangle (Möller–Trumbore style
/// semantics, but with the same watertight test), for tests and as the baseline in bench.
/// hint as in Bvh::first_hit. Throws InputError on a face index out of range.
std::optional<Hit> first_hit_brute_force(const TriangleMesh& mesh, const Ray& ray,
                                         std::uint32_t* hint = nullptr);

}  // namespace aimpath::raycast
