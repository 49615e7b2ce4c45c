// Bounding volume hierarchy over a triangle mesh (SAH build) with a watertight
// ray–triangle test (Woop, Benthin, Wald 2013): a ray through a shared edge or vertex
// hits one of the adjacent triangles, never none. Built once, immutable, shareable
// between threads.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::raycast {

struct BvhOptions {
  int max_leaf_size = 4;  // triangles per leaf at most
};

class Bvh {
 public:
  /// Builds over mesh.faces (the BVH keeps its own copy of the triangle data; mesh may
  /// be destroyed afterwards). Degenerate (zero-area) or non-finite triangles are never hit.
  explicit Bvh(const TriangleMesh& mesh, BvhOptions options = {});

  /// Nearest hit with t in [ray.t_min, ray.t_max], or nullopt. A non-finite or zero
  /// direction never hits. hint (optional, in/out): a triangle tried first — the paper's
  /// coherence trick (§5); on return it holds the hit triangle.
  std::optional<Hit> first_hit(const Ray& ray, std::uint32_t* hint = nullptr) const;

  /// Every hit along the ray with t in [t_min, t_max], sorted by t (a triangle at most once).
  std::vector<Hit> all_hits(const Ray& ray) const;

  /// first_hit for each ray, on `threads` threads (0 = hardware concurrency).
  /// hits.size() must equal rays.size().
  void first_hits(std::span<const Ray> rays, std::span<std::optional<Hit>> hits,
                  int threads = 0) const;

  std::size_t num_triangles() const;
  std::size_t num_nodes() const;
  std::size_t memory_bytes() const;

 private:
  // (private data: owned by src/raycast/bvh.cpp's implementer; the public API above is
  // the contract the path stage codes against)
};

/// The reference: the paper's linear scan over every triangle (Möller–Trumbore style
/// semantics, but with the same watertight test), for tests and as the baseline in bench.
/// hint as in Bvh::first_hit.
std::optional<Hit> first_hit_brute_force(const TriangleMesh& mesh, const Ray& ray,
                                         std::uint32_t* hint = nullptr);

}  // namespace aimpath::raycast
