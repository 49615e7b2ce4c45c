// The BVH's leaves: each leaf's distinct vertices found, and its data written
// (bvh_leaf.hpp).
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "aimpath/core/error.hpp"
#include "bvh_build.hpp"
#include "bvh_leaf.hpp"

namespace aimpath::raycast::detail {
namespace {

// The index of v among a leaf's first n distinct vertices, or n (not among them).
std::uint32_t find_among(const std::uint32_t* local, std::uint32_t n, std::uint32_t v) {
  std::uint32_t j = 0;
  while (j < n && local[j] != v) ++j;
  return j;
}

// Leaves of up to this many triangles have at most 15 distinct vertices: a VertexSet16.
constexpr std::uint32_t kSmallLeaf = 5;

// Up to 16 distinct vertex indices held in registers (SSE2: four of four lanes), searched
// all at once without a branch on the data, and grown in registers too (a vector load
// of words just stored one by one would wait on each store).
class VertexSet16 {
 public:
  // The index of v, added at the end when it is new.
  std::uint32_t find_or_add(std::uint32_t v) {
#if defined(__SSE2__)
    const __m128i x = _mm_set1_epi32(static_cast<int>(v));
    const __m128i e01 = _mm_packs_epi32(_mm_cmpeq_epi32(w_[0], x), _mm_cmpeq_epi32(w_[1], x));
    const __m128i e23 = _mm_packs_epi32(_mm_cmpeq_epi32(w_[2], x), _mm_cmpeq_epi32(w_[3], x));
    const auto mask = static_cast<unsigned>(_mm_movemask_epi8(_mm_packs_epi16(e01, e23)));
    // A match at or past n (an unused lane equal to v) is new too; none: bit 16.
    const std::uint32_t j = std::min(static_cast<std::uint32_t>(std::countr_zero(mask | 0x10000u)), n_);
    // Lane j takes v when it is new (j == n), no lane (16) otherwise.
    const __m128i at = _mm_set1_epi32(static_cast<int>(j == n_ ? n_ : 16u));
    for (int q = 0; q < 4; ++q) {
      const __m128i lane = _mm_set_epi32(4 * q + 3, 4 * q + 2, 4 * q + 1, 4 * q);
      const __m128i put = _mm_cmpeq_epi32(lane, at);
      w_[q] = _mm_or_si128(_mm_and_si128(put, x), _mm_andnot_si128(put, w_[q]));
    }
#else
    std::uint32_t j = find_among(w_, n_, v);
    w_[j] = v;
#endif
    n_ += j == n_ ? 1u : 0u;
    return j;
  }
  std::uint32_t size() const { return n_; }
  // Writes the 16 words (the first size() are the vertices) to out.
  void store(std::uint32_t* out) const {
#if defined(__SSE2__)
    for (int q = 0; q < 4; ++q) _mm_storeu_si128(reinterpret_cast<__m128i*>(out) + q, w_[q]);
#else
    std::copy(w_, w_ + 16, out);
#endif
  }

 private:
#if defined(__SSE2__)
  __m128i w_[4] = {_mm_set1_epi32(-1), _mm_set1_epi32(-1), _mm_set1_epi32(-1), _mm_set1_epi32(-1)};
#else
  std::uint32_t w_[16] = {};
#endif
  std::uint32_t n_ = 0;
};

}  // namespace

void pack_leaves(const TriangleMesh& mesh, const DefaultInitVector<PrimRef>& refs,
                 DefaultInitVector<BvhNode>& nodes, DefaultInitVector<double>& leaf_data,
                 DefaultInitVector<std::uint32_t>& face_ids,
                 DefaultInitVector<std::uint32_t>& leaf_of_face) {
  // Each leaf's data (bvh_leaf.hpp), in the order of the nodes; the nodes' leaf
  // children then point at it instead of at the first slot.
  const std::size_t slots = refs.size();
  face_ids.resize(slots);
  for (std::size_t i = 0; i < slots; ++i) face_ids[i] = refs[i].id();
  // One pass finds each leaf's distinct vertices (in the nodes' order) by a search among
  // the leaf's own few, the next writes the leaves from what it found.
  const auto corners = std::make_unique_for_overwrite<std::uint16_t[]>(3 * slots);  // by slot
  // (16 words of slack: a small leaf's vertices are stored 16 at a time.)
  const auto leaf_vertices = std::make_unique_for_overwrite<std::uint32_t[]>(3 * slots + 16);
  std::vector<std::uint32_t> num_vertices_of_leaf;  // leaf by leaf (their vertices likewise)
  num_vertices_of_leaf.reserve(slots);
  std::size_t words = 0, num_leaf_vertices = 0;
  for (const BvhNode& node : nodes)
    for (int c = 0; c < kBvhWidth; ++c) {
      if (node.count[c] == 0 || node.child[c] == kEmptyChild) continue;
      std::uint32_t* local = &leaf_vertices[num_leaf_vertices];
      std::uint32_t nv = 0;
      // Leaves come roughly in slot order: the faces a few slots on, fetched early.
      const std::size_t ahead = std::min<std::size_t>(node.child[c] + 16, slots - 1);
      __builtin_prefetch(&mesh.faces[face_ids[ahead]]);
      __builtin_prefetch(&mesh.faces[face_ids[std::max<std::size_t>(ahead, 2) - 2]]);
      const std::uint32_t first = node.child[c], end = first + node.count[c];
      if (node.count[c] <= kSmallLeaf) {
        VertexSet16 set;
        for (std::uint32_t i = first; i < end; ++i)
          for (int k = 0; k < 3; ++k)
            corners[3 * i + k] = static_cast<std::uint16_t>(set.find_or_add(mesh.faces[face_ids[i]][k]));
        set.store(local);
        nv = set.size();
      } else {
        for (std::uint32_t i = first; i < end; ++i)
          for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = mesh.faces[face_ids[i]][k];
            const std::uint32_t j = find_among(local, nv, v);
            local[j] = v;
            nv += j == nv ? 1u : 0u;
            corners[3 * i + k] = static_cast<std::uint16_t>(j);  // < 3 · 255
          }
      }
      num_leaf_vertices += nv;
      num_vertices_of_leaf.push_back(nv);
      words += leaf_header_words(node.count[c]) + 3 * nv;
    }
  if (words >= kNone)
    throw InputError("mesh: " + std::to_string(mesh.faces.size()) +
                     " faces: too large for the BVH's 32-bit leaf offsets");
  // One word past the last leaf, zero: the AVX-512 leaf test loads a vertex as four
  // doubles (x, y, z and whatever follows).
  leaf_data.resize(words + 1);
  leaf_data[words] = 0.0;
  leaf_of_face.assign(mesh.faces.size(), kNone);
  std::size_t at = 0, leaf = 0;
  const std::uint32_t* vertex = leaf_vertices.get();
  for (BvhNode& node : nodes)
    for (int c = 0; c < kBvhWidth; ++c) {
      if (node.count[c] == 0 || node.child[c] == kEmptyChild) continue;
      const std::uint32_t first = node.child[c], count = node.count[c];
      const std::size_t nv = num_vertices_of_leaf[leaf++];
      const std::size_t header = leaf_header_words(count);
      auto* bytes = reinterpret_cast<unsigned char*>(&leaf_data[at]);
      std::fill_n(&leaf_data[at], header, 0.0);  // (resize left the words unwritten)
      std::memcpy(bytes, &first, 4);
      std::memcpy(bytes + 4, &count, 4);
      for (std::uint32_t k = 0; k < count; ++k)  // lanes past count and padding stay 0
        for (int j = 0; j < 3; ++j) {
          const auto offset = static_cast<std::uint16_t>(3 * corners[3 * (first + k) + j]);
          std::memcpy(bytes + 8 + kLeafGroupBytes * (k / 4) + 8 * j + 2 * (k % 4), &offset, 2);
        }
      double* v = &leaf_data[at + header];
      for (std::size_t k = 0; k < nv; ++k)
        for (int a = 0; a < 3; ++a) v[3 * k + a] = mesh.vertices[vertex[k]][a];
      vertex += nv;
      for (std::uint32_t i = first; i < first + count; ++i)
        leaf_of_face[face_ids[i]] = static_cast<std::uint32_t>(at);
      node.child[c] = static_cast<std::uint32_t>(at);
      at += header + 3 * nv;
    }
}

}  // namespace aimpath::raycast::detail
