// The BVH's leaves (private to src/raycast): how a leaf's triangles are stored in
// Bvh::leaf_data_, written by pack_leaves (bvh_leaves.cpp), read by the traversal
// (bvh_traverse.cpp) and by BvhInternals::leaf_faces. In an unnamed namespace: each file
// that includes it has its own copy, with internal linkage, so the traversal inlines the
// leaf test as when all was one file (with external linkage GCC 12 schedules the AVX2
// leaf test differently).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace aimpath::raycast::detail {
namespace {

// A leaf's data in Bvh::leaf_data_ (8-byte words; the node's child[c] is the offset of
// its first word, count[c] its triangles):
//   bytes 0..3                uint32 first slot (into face_ids_)
//   bytes 4..7                uint32 count (for the hint)
//   bytes 8..                 the corners in groups of four triangles (24 bytes a group):
//                             uint16 c0[4], c1[4], c2[4], corner j of the group's triangle
//                             l as the offset (3 × its local vertex index) of its vertex
//                             in the leaf's vertices; lanes past count are 0
//   then                      the leaf's distinct vertices, 3 doubles each
// Vertices shared inside a leaf are stored once (a heightfield leaf of 4 triangles has
// about 6 distinct vertices): the exact test reads them from the leaf's own cache lines.
// A group's three rows are the gather offsets of the AVX2 leaf test as they are (one
// zero-extending load each: no index vector assembled on the stack).
constexpr std::size_t kLeafGroupBytes = 24;
std::size_t leaf_header_words(std::size_t count) {
  return (8 + kLeafGroupBytes * ((count + 3) / 4) + 7) / 8;
}

struct LeafView {
  std::uint32_t first_slot;
  std::uint32_t count;
  const unsigned char* idx;  // the corner groups
  const double* vertices;

  LeafView(const double* data, std::uint32_t ref) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(data + ref);
    std::memcpy(&first_slot, bytes, 4);
    std::memcpy(&count, bytes + 4, 4);
    idx = bytes + 8;
    vertices = data + ref + leaf_header_words(count);
  }
  // With the count known (the node's count[c], equal to the header's): the vertices'
  // address then does not wait for the header's load.
  LeafView(const double* data, std::uint32_t ref, std::uint32_t known_count) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(data + ref);
    std::memcpy(&first_slot, bytes, 4);
    count = known_count;
    idx = bytes + 8;
    vertices = data + ref + leaf_header_words(known_count);
  }
  // Corner j (0..2) of triangle k of the leaf.
  const double* corner(std::uint32_t k, int j) const {
    std::uint16_t i;
    std::memcpy(&i, idx + kLeafGroupBytes * (k / 4) + 8 * j + 2 * (k % 4), 2);
    return vertices + i;
  }
};

}  // namespace
}  // namespace aimpath::raycast::detail
