// The BVH's build, in three steps (private to src/raycast): a binned SAH build of a binary
// tree over the triangles' boxes (bvh_builder.cpp), collapsed into the 8-wide tree
// (bvh_collapse.cpp), whose leaves then get their triangles' data (bvh_leaves.cpp).
#pragma once

#include <bit>
#include <cstdint>

#include "aimpath/core/default_init_allocator.hpp"
#include "aimpath/core/types.hpp"
#include "bvh_node.hpp"

namespace aimpath::raycast::detail {

// A triangle's box, rounded outwards to float, in 4 lanes (so the build can grow boxes
// with one SIMD min and max); lane 3 is padding, for hi the face index (which box
// arithmetic never reads back).
struct PrimRef {
  alignas(16) float lo[4];
  alignas(16) float hi[4];
  std::uint32_t id() const { return std::bit_cast<std::uint32_t>(hi[3]); }
  float centroid(int a) const { return lo[a] + hi[a]; }  // twice the centroid
};

// A node of the binary build tree (the wide tree is collapsed from it): float box
// (lo x, y, z, hi x, y, z); a leaf holds count triangles from first_or_right, an inner
// node (count == 0) has its children at index + 1 and first_or_right.
struct BinNode {
  float bounds[6];
  std::uint32_t first_or_right;
  std::uint32_t count;
};
static_assert(sizeof(BinNode) == 32);

/// Builds the binary tree over refs (reordered: a leaf's triangles are consecutive) into
/// nodes (root 0, a left child right after its parent), leaves of at most max_leaf
/// triangles, with up to `bins` bins per axis. Returns the depth of the deepest leaf.
int build_binary_tree(DefaultInitVector<PrimRef>& refs, DefaultInitVector<BinNode>& nodes,
                      int max_leaf, int bins);

/// Collapses the binary tree into the 8-wide one, into *wide (leaf children still point at
/// their first slot in refs). Returns the depth of the deepest wide leaf (root = 0).
/// Throws InputError beyond the 2^24 nodes that 32-bit byte offsets reach.
int collapse(const DefaultInitVector<BinNode>& bin, DefaultInitVector<BvhNode>* wide);

/// Writes each leaf's data (bvh_leaf.hpp) into leaf_data, in the order of the nodes, and
/// points the nodes' leaf children at it; face_ids and leaf_of_face as Bvh's members. refs
/// as the build left them. Throws InputError when the data outgrow 32-bit offsets.
void pack_leaves(const TriangleMesh& mesh, const DefaultInitVector<PrimRef>& refs,
                 DefaultInitVector<BvhNode>& nodes, DefaultInitVector<double>& leaf_data,
                 DefaultInitVector<std::uint32_t>& face_ids,
                 DefaultInitVector<std::uint32_t>& leaf_of_face);

}  // namespace aimpath::raycast::detail
