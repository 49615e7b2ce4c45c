// Bounding volume hierarchy over a triangle mesh (SAH build) with a watertight
// ray–triangle test (Woop, Benthin, Wald 2013): a ray through a shared edge or vertex
// hits one of the adjacent triangles, never none. Built once, immutable, shareable
// between threads.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/detail/huge_page_allocator.hpp"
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
  /// Throws InputError on a face index >= mesh.vertices.size() or options out of range.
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
  std::size_t num_nodes() const;
  /// Heap bytes held by the BVH (nodes, its copy of vertices and faces).
  std::size_t memory_bytes() const;
  /// Depth of the deepest leaf (root = 0); bounded by the build, see bvh.cpp.
  int depth() const { return depth_; }

  /// A 32-byte node: float box rounded outwards (bounds = lo x, y, z, hi x, y, z); a leaf
  /// holds count triangles from first_or_right, an inner node (count == 0) has its
  /// children at index + 1 and first_or_right (nodes in depth-first order).
  struct Node {
    float bounds[6];
    std::uint32_t first_or_right;
    std::uint32_t count;
  };
  /// The nodes, root first, depth-first (for tests and tools that draw the tree).
  std::span<const Node> nodes() const { return nodes_; }

  /// One vertex of the BVH's own copy, in double so hits are exact to the mesh.
  struct Vertex {
    double p[3];
  };

 private:
  detail::HugeVector<Node> nodes_;
  detail::HugeVector<Vertex> vertices_;                     // renumbered in first-use order
  detail::HugeVector<std::array<std::uint32_t, 3>> faces_;  // leaf order, into vertices_
  detail::HugeVector<std::uint32_t> face_ids_;              // leaf order -> mesh.faces index
  detail::HugeVector<std::uint32_t> slot_of_face_;          // mesh.faces index -> leaf order
  int depth_ = 0;
};

/// The reference: the paper's linear scan over every triangle (Möller–Trumbore style
/// semantics, but with the same watertight test), for tests and as the baseline in bench.
/// hint as in Bvh::first_hit. Throws InputError on a face index out of range.
std::optional<Hit> first_hit_brute_force(const TriangleMesh& mesh, const Ray& ray,
                                         std::uint32_t* hint = nullptr);

}  // namespace aimpath::raycast
