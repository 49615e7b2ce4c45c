// The BVH's 8-wide node and the bounds the build guarantees (private to src/raycast; tests
// and tools that look into a tree include it, see BvhInternals).
//
// Layout (Bvh::Node, 256 bytes = four cache lines, 64-byte aligned, depth-first, root 0):
//   bytes   0..191  float bounds[6][8]: lo x | lo y | lo z | hi x | hi y | hi z, each a row
//                   of 8 lanes, lane c = child c (SoA: one AVX load, or two SSE loads, per
//                   plane), rounded outwards from the double triangles; an empty lane is
//                   lo +inf, hi -inf
//   bytes 192..223  uint32 child[8]: the inner node's byte offset from the root (count 0;
//                   its index times 256: the traversal adds it to the root without a
//                   shift), offset of the leaf's data in leaf_data_ (count > 0, layout in
//                   bvh_leaf.hpp), or kEmptyChild (no child; its box is empty)
//   bytes 224..231  uint8 count[8]: triangles of a leaf child, 0 for an inner child
//   bytes 232..255  padding
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include "aimpath/raycast/bvh.hpp"

namespace aimpath::raycast {

/// Children per node.
inline constexpr int kBvhWidth = 8;
/// child[c] of a slot without a child.
inline constexpr std::uint32_t kEmptyChild = 0xffffffffu;

struct alignas(64) Bvh::Node {
  float bounds[6][kBvhWidth];
  std::uint32_t child[kBvhWidth];
  std::uint8_t count[kBvhWidth];
  std::uint32_t pad[6];
};

/// A look into a built tree, for tests and tools that draw it.
struct BvhInternals {
  using Node = Bvh::Node;
  /// The nodes, root first, depth-first (a child after its parent).
  static std::span<const Node> nodes(const Bvh& bvh) { return bvh.nodes_; }
  /// The index in nodes() of inner child c of node (count[c] == 0, child[c] != kEmptyChild).
  static std::size_t inner_child(const Node& node, int c) { return node.child[c] / sizeof(Node); }
  /// The mesh.faces indices of the triangles of leaf child c of node, one of nodes(); only
  /// for a leaf child (node.count[c] > 0; else undefined).
  static std::span<const std::uint32_t> leaf_faces(const Bvh& bvh, const Node& node, int c);
};

using BvhNode = BvhInternals::Node;
static_assert(sizeof(BvhNode) == 256);

namespace detail {

/// An index or a face that is none (a miss, a face without a leaf).
inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
inline constexpr float kInf = std::numeric_limits<float>::infinity();

// Below this depth the build follows the SAH; deeper, it splits at the centroid median,
// so the binary depth is at most kSahDepth + 32; the wide tree is no deeper (plus one for
// a root that is a leaf), and a wide traversal leaves at most 3 entries per level on its
// stack plus the 8 of the node at hand, so the fixed stack cannot overflow.
inline constexpr int kSahDepth = 48;
inline constexpr int kMaxWideDepth = kSahDepth + 33;
inline constexpr int kStackSize = 7 * kMaxWideDepth + 8;

}  // namespace detail
}  // namespace aimpath::raycast
