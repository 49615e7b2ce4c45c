// BVH: a binned SAH build of a binary tree (one thread), collapsed into an 8-wide tree;
// conservative float box tests of a node's eight children at once (AVX-512 or AVX2 when
// the CPU has it, chosen at run time, else two SSE halves, or plain C++;
// bvh_traverse.inc); each leaf holds its triangles' vertices inline, tested with the
// double watertight test of watertight.hpp (four at a time with AVX2 / AVX-512, the same
// operations, so the same bits).
//
// Layout (Bvh::Node, 256 bytes = four cache lines, 64-byte aligned, depth-first, root 0):
//   bytes   0..191  float bounds[6][8]: lo x | lo y | lo z | hi x | hi y | hi z, each a row
//                   of 8 lanes, lane c = child c (SoA: one AVX load, or two SSE loads, per
//                   plane), rounded outwards from the double triangles; an empty lane is
//                   lo +inf, hi -inf
//   bytes 192..223  uint32 child[8]: the inner node's byte offset from the root (count 0;
//                   its index times 256), offset of the leaf's data in leaf_data_ (count
//                   > 0), or kEmpty
//   bytes 224..231  uint8 count[8]: triangles of a leaf child, 0 for an inner child
//   bytes 232..255  padding
// Leaf data (layout at leaf_header_words): the first slot and count, the corners as
// 16-bit offsets into the leaf's own distinct vertices (in groups of four triangles, the
// AVX2 test's gather offsets as stored), then those vertices in double; a leaf's test
// reads one run of memory and no mesh-wide index. face_ids_[slot] is the mesh face (read
// only for a hit), leaf_of_face_ the leaf holding a face (the hint).
// Memory on the 1M-triangle seabed: 58 k nodes (15 MB), leaf data 52 MB (~52 bytes a
// triangle: a heightfield leaf of 4 triangles has about 6 distinct vertices), 8 MB maps;
// memory_bytes() 73.4 MB.
#include "aimpath/raycast/bvh.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
// The AVX2 box and leaf tests, chosen at run time (x86-64 with GCC: #pragma GCC target).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define AIMPATH_BVH_HAVE_AVX2 1
#include <immintrin.h>
#endif
#include "aimpath/core/error.hpp"
#include "aimpath/core/parallel_for.hpp"
#include "box_ray.hpp"
#include "float_round.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr float kInf = std::numeric_limits<float>::infinity();

// Below this depth the build follows the SAH; deeper, it splits at the centroid median,
// so the binary depth is at most kSahDepth + 32; the wide tree is no deeper (plus one for
// a root that is a leaf), and a wide traversal leaves at most 3 entries per level on its
// stack plus the 8 of the node at hand, so the fixed stack cannot overflow.
constexpr int kSahDepth = 48;
constexpr int kMaxWideDepth = kSahDepth + 33;
constexpr int kStackSize = 7 * kMaxWideDepth + 8;

// SAH costs of the binary build, relative to one triangle test: a high traversal cost
// makes leaves of up to max_leaf_size triangles (tested four at a time) instead of many
// small ones, so fewer, fuller wide nodes (on the 1M seabed 58 k nodes at 3, 68 k at 2,
// and faster rays; measured with bench_raycast).
constexpr float kTraversalCost = 3.0f;
constexpr float kTriangleCost = 1.0f;

// Nodes with more triangles than this bin along their widest axis only.
constexpr std::uint32_t kOneAxisAbove = 64;

// A node of the binary build tree (the wide tree is collapsed from it): float box
// (lo x, y, z, hi x, y, z); a leaf holds count triangles from first_or_right, an inner
// node (count == 0) has its children at index + 1 and first_or_right.
struct BinNode {
  float bounds[6];
  std::uint32_t first_or_right;
  std::uint32_t count;
};
static_assert(sizeof(BinNode) == 32);
static_assert(sizeof(Bvh::Node) == 256);

using detail::round_down;
using detail::round_up;

// Boxes and primitive references use 4 float lanes so the compiler can grow them with
// one SIMD min and max; lane 3 is padding (for PrimRef::hi it carries the face index,
// which box arithmetic never reads back).
struct Box {
  alignas(16) float lo[4] = {kInf, kInf, kInf, kInf};
  alignas(16) float hi[4] = {-kInf, -kInf, -kInf, -kInf};

  // plo, phi: 16-byte aligned, 4 lanes.
  void grow(const float* plo, const float* phi) {
#if defined(__SSE2__)
    _mm_store_ps(lo, _mm_min_ps(_mm_load_ps(lo), _mm_load_ps(plo)));
    _mm_store_ps(hi, _mm_max_ps(_mm_load_ps(hi), _mm_load_ps(phi)));
#else
    for (int a = 0; a < 4; ++a) {
      lo[a] = std::min(lo[a], plo[a]);
      hi[a] = std::max(hi[a], phi[a]);
    }
#endif
  }
  void grow(const Box& b) { grow(b.lo, b.hi); }
#if defined(__SSE2__)
  void grow(__m128 plo, __m128 phi) {
    _mm_store_ps(lo, _mm_min_ps(_mm_load_ps(lo), plo));
    _mm_store_ps(hi, _mm_max_ps(_mm_load_ps(hi), phi));
  }
#endif
  float half_area() const {
    const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    return dx < 0.0f ? 0.0f : dx * dy + dy * dz + dz * dx;
  }
};

struct PrimRef {
  alignas(16) float lo[4];
  alignas(16) float hi[4];
  std::uint32_t id() const { return std::bit_cast<std::uint32_t>(hi[3]); }
  float centroid(int a) const { return lo[a] + hi[a]; }  // twice the centroid
};

// A bin of the SAH sweep.
// A bin of the SAH sweep: the bounds and the centroid bounds of its primitives (so the
// partition need not gather the sides' centroid bounds again), and their number.
struct Bin {
  Box box;
  Box centroids;
  std::uint32_t count = 0;

  void add(const PrimRef& p) {
#if defined(__SSE2__)
    // In registers (lane 3 of hi, the face index, masked off): a vector load of
    // scalar stores would stall on store forwarding.
    const __m128 lo = _mm_load_ps(p.lo), hi = _mm_load_ps(p.hi);
    const __m128 c = _mm_add_ps(lo, _mm_and_ps(hi, _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1))));
    box.grow(lo, hi);
    centroids.grow(c, c);
#else
    const float c[4] = {p.centroid(0), p.centroid(1), p.centroid(2), 0.0f};
    box.grow(p.lo, p.hi);
    centroids.grow(c, c);
#endif
    ++count;
  }
  void add(const Bin& b) {
    box.grow(b.box);
    centroids.grow(b.centroids);
    count += b.count;
  }
};

#if defined(__SSE2__)
// A box grown in registers (lanes 0..2; the same bits as Box::grow and Box::half_area).
struct Grower {
  __m128 lo = _mm_set1_ps(kInf);
  __m128 hi = _mm_set1_ps(-kInf);
  void grow(const float* plo, const float* phi) {
    lo = _mm_min_ps(lo, _mm_load_ps(plo));
    hi = _mm_max_ps(hi, _mm_load_ps(phi));
  }
  // dx·dy + dy·dz + dz·dx in Box::half_area's order; 0 for an empty box. Lane 3 (hi's
  // is a face index, a denormal as a float, whose arithmetic would take a microcode
  // assist) is zeroed first.
  float half_area() const {
    const __m128 mask = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
    const __m128 d = _mm_sub_ps(_mm_and_ps(hi, mask), _mm_and_ps(lo, mask));
    const __m128 p = _mm_mul_ps(d, _mm_shuffle_ps(d, d, _MM_SHUFFLE(3, 0, 2, 1)));  // xy yz zx
    const float sum = (_mm_cvtss_f32(p) + _mm_cvtss_f32(_mm_shuffle_ps(p, p, 1))) +
                      _mm_cvtss_f32(_mm_shuffle_ps(p, p, 2));
    return _mm_cvtss_f32(d) < 0.0f ? 0.0f : sum;
  }
};
#else
struct Grower : Box {
  using Box::grow;
};
#endif

class Builder {
 public:
  Builder(DefaultInitVector<PrimRef>& refs, DefaultInitVector<BinNode>& nodes,
          int max_leaf, int bins)
      : refs_(refs), nodes_(nodes), max_leaf_(max_leaf), max_bins_(static_cast<std::uint32_t>(bins)) {}

  int build() {
    // About 0.6 binary nodes per triangle with leaves of up to 4 on meshes (the SAH costs
    // favour full leaves); soups may need more and grow the array (it is temporary).
    nodes_.reserve(refs_.size() * 2 / 3 + 1);
    Bin all;  // the root's bounds and centroid bounds
    for (const PrimRef& p : refs_) all.add(p);
    const Box box = all.box, centroids = all.centroids;
    recurse(0, static_cast<std::uint32_t>(refs_.size()), box, centroids, 0);
    return max_depth_;
  }

 private:
  struct Split {
    std::uint32_t mid;  // end: make a leaf
    Box box[2];         // bounds and centroid bounds of the two sides
    Box centroids[2];
  };

  // How a node's primitives fall into bins: num_bins along each axis with scale[a] > 0
  // (the widest centroid axis only above kOneAxisAbove primitives, where most of the
  // build's time goes: a third of the work, and the SAH cost of the split barely
  // changes). Small nodes get fewer bins: the per-node cost of the sweep then stays
  // proportional to the primitives.
  struct Grid {
    int num_bins = 0;
    float lo[3] = {0.0f, 0.0f, 0.0f};
    float scale[3] = {0.0f, 0.0f, 0.0f};
  };
  // The best split of a sweep: left = bins <= bin of axis, at this SAH cost.
  struct Choice {
    float cost = kInf;
    int axis = -1;
    int bin = 0;
  };

  Grid make_grid(std::uint32_t n, const Box& centroids, int widest) const {
    Grid g;
    g.num_bins = static_cast<int>(std::clamp<std::uint32_t>(n, 2, max_bins_));
    const bool one_axis = n > kOneAxisAbove;
    for (int a = 0; a < 3; ++a) {
      const float extent = centroids.hi[a] - centroids.lo[a];
      g.lo[a] = centroids.lo[a];
      g.scale[a] = extent > 0.0f && (!one_axis || a == widest)
                       ? static_cast<float>(g.num_bins) * (1.0f - 1e-6f) / extent
                       : 0.0f;
    }
    return g;
  }

  void recurse(std::uint32_t begin, std::uint32_t end, const Box& box, const Box& centroids,
               int depth) {
    max_depth_ = std::max(max_depth_, depth);
    const std::uint32_t index = static_cast<std::uint32_t>(nodes_.size());
    nodes_.emplace_back();
    for (int a = 0; a < 3; ++a) {
      nodes_[index].bounds[a] = box.lo[a];
      nodes_[index].bounds[3 + a] = box.hi[a];
    }
    const std::uint32_t n = end - begin;
    Split s;
    s.mid = end;
    if (n > 1) split(begin, end, box, centroids, depth, &s);
    if (s.mid == end) {
      nodes_[index].first_or_right = begin;
      nodes_[index].count = n;
      return;
    }
    recurse(begin, s.mid, s.box[0], s.centroids[0], depth + 1);
    nodes_[index].first_or_right = static_cast<std::uint32_t>(nodes_.size());
    nodes_[index].count = 0;
    recurse(s.mid, end, s.box[1], s.centroids[1], depth + 1);
  }

  void split(std::uint32_t begin, std::uint32_t end, const Box& box, const Box& centroids,
             int depth, Split* s) {
    const std::uint32_t n = end - begin;
    int widest = 0;
    for (int a = 1; a < 3; ++a)
      if (centroids.hi[a] - centroids.lo[a] > centroids.hi[widest] - centroids.lo[widest])
        widest = a;
    if (centroids.hi[widest] <= centroids.lo[widest]) {  // all centroids coincide
      if (n > static_cast<std::uint32_t>(max_leaf_)) split_at(begin, end, begin + n / 2, s);
      return;
    }
    if (depth >= kSahDepth) return median_split(begin, end, widest, s);
    // A split costs at least the traversal (the sweep's cost is never negative), so a
    // node of no more triangles than that is a leaf without binning.
    if (n <= static_cast<std::uint32_t>(max_leaf_) &&
        kTriangleCost * static_cast<float>(n) <= kTraversalCost)
      return;
    const Grid g = make_grid(n, centroids, widest);
    split_binned(begin, end, box, g, widest, s);
  }

  // Whether the node is better a leaf than split at the best cost found (or unsplittable).
  bool leaf_is_better(std::uint32_t n, const Box& box, float best_cost) const {
    const float area = box.half_area();
    const float leaf_cost = kTriangleCost * static_cast<float>(n);
    const float split_cost =
        area > 0.0f ? kTraversalCost + kTriangleCost * best_cost / area : kInf;
    return n <= static_cast<std::uint32_t>(max_leaf_) && leaf_cost <= split_cost;
  }

  // Bins the node (one axis: two sets of bins, even and odd primitives, so neighbours,
  // often in one bin, do not wait on each other's bin update; three axes: one pass with
  // SSE), sweeps each binned axis for the best SAH split, partitions by bin; the sides'
  // bounds and centroid bounds come from the bins.
  void split_binned(std::uint32_t begin, std::uint32_t end, const Box& box, const Grid& g,
                    int widest, Split* s) {
    const int num_bins = g.num_bins;
    auto& bins = bin_scratch_;
    for (int a = 0; a < 3; ++a)
      if (g.scale[a] != 0.0f)
        for (int b = 0; b < num_bins; ++b) bins[a][b] = Bin{};
    if (end - begin > kOneAxisAbove) {
      const int a = widest;
      const float c_lo = g.lo[a], c_scale = g.scale[a];
      Bin* odd = odd_scratch_;
      for (int b = 0; b < num_bins; ++b) odd[b] = Bin{};
      std::uint32_t i = begin;
      for (; i + 1 < end; i += 2) {
        const PrimRef& p = refs_[i];
        const PrimRef& q = refs_[i + 1];
        bins[a][bin_of(p.centroid(a), c_lo, c_scale, num_bins)].add(p);
        odd[bin_of(q.centroid(a), c_lo, c_scale, num_bins)].add(q);
      }
      if (i < end) bins[a][bin_of(refs_[i].centroid(a), c_lo, c_scale, num_bins)].add(refs_[i]);
      for (int b = 0; b < num_bins; ++b) bins[a][b].add(odd[b]);
    } else {
#if defined(__SSE2__)
      // Lane 3 of hi carries the face index: masked off before any arithmetic.
      const __m128 mask = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
      const __m128 c_lo = _mm_set_ps(0.0f, g.lo[2], g.lo[1], g.lo[0]);
      const __m128 c_scale = _mm_set_ps(0.0f, g.scale[2], g.scale[1], g.scale[0]);
      const __m128 last = _mm_set1_ps(static_cast<float>(num_bins - 1));
      alignas(16) std::int32_t k[4];
      for (std::uint32_t i = begin; i < end; ++i) {
        const __m128 lo = _mm_load_ps(refs_[i].lo);
        const __m128 hi = _mm_load_ps(refs_[i].hi);
        const __m128 c = _mm_add_ps(lo, _mm_and_ps(hi, mask));
        const __m128 b = _mm_min_ps(
            _mm_max_ps(_mm_mul_ps(_mm_sub_ps(c, c_lo), c_scale), _mm_setzero_ps()), last);
        _mm_store_si128(reinterpret_cast<__m128i*>(k), _mm_cvttps_epi32(b));
        for (int a = 0; a < 3; ++a) {
          Bin& bin = bins[a][k[a]];
          bin.box.grow(lo, hi);
          bin.centroids.grow(c, c);
          ++bin.count;
        }
      }
#else
      for (std::uint32_t i = begin; i < end; ++i)
        for (int a = 0; a < 3; ++a)
          bins[a][bin_of(refs_[i].centroid(a), g.lo[a], g.scale[a], num_bins)].add(refs_[i]);
#endif
    }

    Choice best;
    float right_area[64];
    std::uint32_t right_count[64];
    for (int a = 0; a < 3; ++a) {
      if (g.scale[a] == 0.0f) continue;
      const Bin* row = bins[a];
      Grower right;
      std::uint32_t count = 0;
      for (int b = num_bins - 1; b > 0; --b) {
        right.grow(row[b].box.lo, row[b].box.hi);
        count += row[b].count;
        right_area[b] = right.half_area();
        right_count[b] = count;
      }
      Grower left;
      count = 0;
      for (int b = 0; b < num_bins - 1; ++b) {
        left.grow(row[b].box.lo, row[b].box.hi);
        count += row[b].count;
        if (count == 0 || right_count[b + 1] == 0) continue;
        const float cost = left.half_area() * static_cast<float>(count) +
                           right_area[b + 1] * static_cast<float>(right_count[b + 1]);
        if (cost < best.cost) best = {cost, a, b};
      }
    }
    if (leaf_is_better(end - begin, box, best.cost)) return;
    if (best.axis < 0) return median_split(begin, end, widest, s);

    const int a = best.axis;
    const std::uint32_t mid = partition(begin, end, [&](const PrimRef& p) {
      return bin_of(p.centroid(a), g.lo[a], g.scale[a], num_bins) <= best.bin;
    });
    if (mid == begin || mid == end) return median_split(begin, end, widest, s);
    s->mid = mid;
    for (int b = 0; b < num_bins; ++b) {
      s->box[b <= best.bin ? 0 : 1].grow(bins[a][b].box);
      s->centroids[b <= best.bin ? 0 : 1].grow(bins[a][b].centroids);
    }
  }

  // Branch-free Lomuto partition of [begin, end) by left(primitive); returns the first of
  // the right side. The side of a primitive is a coin toss to the branch
  // predictor, so every element is swapped and the side only moves mid.
  template <class Left>
  std::uint32_t partition(std::uint32_t begin, std::uint32_t end, Left&& left) {
    std::uint32_t mid = begin;
    for (std::uint32_t i = begin; i < end; ++i) {
      const PrimRef p = refs_[i];
      const bool is_left = left(p);
      refs_[i] = refs_[mid];
      refs_[mid] = p;
      mid += is_left ? 1u : 0u;
    }
    return mid;
  }

  void median_split(std::uint32_t begin, std::uint32_t end, int axis, Split* s) {
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(refs_.begin() + begin, refs_.begin() + mid, refs_.begin() + end,
                     [axis](const PrimRef& a, const PrimRef& b) {
                       return a.centroid(axis) < b.centroid(axis);
                     });
    split_at(begin, end, mid, s);
  }

  // Split at mid as the primitives lie, with a pass for the two sides' bounds.
  void split_at(std::uint32_t begin, std::uint32_t end, std::uint32_t mid, Split* s) {
    s->mid = mid;
    for (std::uint32_t i = begin; i < end; ++i) {
      const PrimRef& p = refs_[i];
      const int side = i < mid ? 0 : 1;
      alignas(16) const float c[4] = {p.centroid(0), p.centroid(1), p.centroid(2), 0.0f};
      s->box[side].grow(p.lo, p.hi);
      s->centroids[side].grow(c, c);
    }
  }

  static int bin_of(float c, float lo, float scale, int num_bins) {
    const int b = static_cast<int>((c - lo) * scale);
    return std::clamp(b, 0, num_bins - 1);
  }

  DefaultInitVector<PrimRef>& refs_;
  DefaultInitVector<BinNode>& nodes_;
  int max_leaf_;
  std::uint32_t max_bins_;  // BvhOptions::sah_bins
  int max_depth_ = 0;
  Bin bin_scratch_[3][64];  // used by one split_binned() at a time, before recursing
  Bin odd_scratch_[64];
};

using detail::BoxRay;
using detail::kBoxSlack;
using detail::make_box_ray;
using detail::t_max_for_boxes;

// The rows of Node::bounds that hold the near and the far plane of each axis, as byte
// offsets into bounds, for a ray whose direction has the signs (bit a: axis a negative).
struct BoundsRows {
  std::ptrdiff_t near_bytes[3];
  std::ptrdiff_t far_bytes[3];
};

constexpr std::array<BoundsRows, 8> bounds_rows_by_signs() {
  constexpr std::ptrdiff_t kRowBytes = sizeof(Bvh::Node::bounds[0]);
  std::array<BoundsRows, 8> rows{};
  for (unsigned signs = 0; signs < 8; ++signs)
    for (int a = 0; a < 3; ++a) {
      const int negative = static_cast<int>(signs >> a) & 1;
      rows[signs].near_bytes[a] = kRowBytes * (a + 3 * negative);
      rows[signs].far_bytes[a] = kRowBytes * (a + 3 - 3 * negative);
    }
  return rows;
}
constexpr std::array<BoundsRows, 8> kBoundsRows = bounds_rows_by_signs();

// The ray's box data with the near/far plane rows of a Node chosen by the direction signs.
struct WideRay {
  BoxRay r;
  BoundsRows rows;
  // The row (0..5) of Node::bounds that the byte offset b points at.
  static int row(std::ptrdiff_t b) { return static_cast<int>(b / sizeof(Bvh::Node::bounds[0])); }
};

// (The rows from a table: computed axis by axis they were an eighth of the set-up.)
[[gnu::always_inline]] inline void make_wide_ray(const detail::PreparedRay& r, WideRay* w) {
  make_box_ray(r, &w->r);
  w->rows = kBoundsRows[w->r.signs];
}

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

// The nearest hit so far; t in the prepared ray's units.
struct Nearest {
  double t;
  std::uint32_t id = kNone;
  detail::Candidate hit{};
};

[[gnu::always_inline]] inline void test_triangle(const detail::PreparedRay& r,
                                                 const LeafView& leaf, std::uint32_t k,
                                                 const std::uint32_t* ids, Nearest* best) {
  detail::Candidate c;
  if (detail::intersect(r, leaf.corner(k, 0), leaf.corner(k, 1), leaf.corner(k, 2), best->t,
                        &c)) {
    const std::uint32_t id = ids[leaf.first_slot + k];
    if (detail::nearer(c.t, id, best->t, best->id)) {
      best->hit = c;
      best->t = c.t;
      best->id = id;
    }
  }
}

// A stack entry: a child reference as in Node (count 0: inner node) and its entry.
struct StackEntry {
  std::uint32_t ref;
  std::uint32_t count;
  float t;
};

namespace base {
#include "bvh_traverse.inc"
}  // namespace base

#if defined(AIMPATH_BVH_HAVE_AVX2)
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#define AIMPATH_BVH_AVX2 1
namespace avx2 {
#include "bvh_traverse.inc"
}  // namespace avx2
#pragma GCC pop_options
// AVX-512: the AVX2 code (256-bit vectors) with AIMPATH_BVH_AVX512 defined: the leaf's
// corners picked out of whole vertices by permutes instead of gathered (slow on this EPYC,
// Zen 4). (The box test keeps AVX2's compare and movemask: faster here than a mask compare
// and kmov, 1.4 % on camera rays.)
#pragma GCC push_options
#pragma GCC target("avx2,fma,avx512f,avx512vl,avx512bw,avx512dq")
#define AIMPATH_BVH_AVX512 1
namespace avx512 {
#include "bvh_traverse.inc"
}  // namespace avx512
#undef AIMPATH_BVH_AVX512
#undef AIMPATH_BVH_AVX2
#pragma GCC pop_options
#endif

bool isa_supported(detail::BvhIsa isa) {
  switch (isa) {
    case detail::BvhIsa::kScalar: return true;
#if defined(__SSE2__)
    case detail::BvhIsa::kSse: return true;
#endif
#if defined(AIMPATH_BVH_HAVE_AVX2)
    case detail::BvhIsa::kAvx2:  // FMA too: std::fma (exact_sign_difference) compiles to it
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case detail::BvhIsa::kAvx512:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
             __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
#endif
    default: return false;
  }
}

detail::BvhIsa best_isa() {
  for (const auto isa : {detail::BvhIsa::kAvx512, detail::BvhIsa::kAvx2, detail::BvhIsa::kSse})
    if (isa_supported(isa)) return isa;
  return detail::BvhIsa::kScalar;
}

// The box test in use: the best the CPU has, unless a test forced another.
std::atomic<detail::BvhIsa> g_isa{best_isa()};

template <bool kNonNegative, class Leaf>
void traverse_isa(const Bvh::Node* nodes, const double* data, const WideRay& w, double* t_max,
                  Leaf& leaf) {
  switch (g_isa.load(std::memory_order_relaxed)) {
#if defined(AIMPATH_BVH_HAVE_AVX2)
    case detail::BvhIsa::kAvx512:
      return avx512::traverse_wide<kNonNegative, true>(nodes, data, w, t_max, leaf);
    case detail::BvhIsa::kAvx2:
      return avx2::traverse_wide<kNonNegative, true>(nodes, data, w, t_max, leaf);
#endif
    case detail::BvhIsa::kSse:
      return base::traverse_wide<kNonNegative, true>(nodes, data, w, t_max, leaf);
    default:
      return base::traverse_wide<kNonNegative, false>(nodes, data, w, t_max, leaf);
  }
}

template <bool kNonNegative>
void nearest_isa(const Bvh::Node* nodes, const WideRay& w, const double* data,
                 const std::uint32_t* ids, const detail::PreparedRay& r, Nearest* best) {
  switch (g_isa.load(std::memory_order_relaxed)) {
#if defined(AIMPATH_BVH_HAVE_AVX2)
    case detail::BvhIsa::kAvx512:
      return avx512::nearest_hit<kNonNegative, true>(nodes, w, data, ids, r, best);
    case detail::BvhIsa::kAvx2:
      return avx2::nearest_hit<kNonNegative, true>(nodes, w, data, ids, r, best);
#endif
    case detail::BvhIsa::kSse:
      return base::nearest_hit<kNonNegative, true>(nodes, w, data, ids, r, best);
    default:
      return base::nearest_hit<kNonNegative, false>(nodes, w, data, ids, r, best);
  }
}

template <class Leaf>
void traverse(const DefaultInitVector<Bvh::Node>& nodes, const double* data,
              const detail::PreparedRay& r, double* t_max, Leaf&& leaf) {
  if (nodes.empty()) return;
  WideRay w;
  make_wide_ray(r, &w);
  if (w.r.t_min >= 0.0f) return traverse_isa<true>(nodes.data(), data, w, t_max, leaf);
  traverse_isa<false>(nodes.data(), data, w, t_max, leaf);
}

// Collapses the binary tree into the 8-wide one: each wide node takes the two children
// of a binary inner node, then opens its largest inner child (by surface area) until it
// has eight; inner children are written as byte offsets from the root (Bvh::Node::child).
// Returns the depth of the deepest wide leaf (root = 0). Throws InputError beyond the
// 2^24 nodes that 32-bit offsets reach.
class Collapser {
 public:
  Collapser(const DefaultInitVector<BinNode>& bin, DefaultInitVector<Bvh::Node>* wide)
      : bin_(bin), wide_(*wide) {}

  int run() {
    // Leaves under each binary node (children come after their parent).
    leaves_.resize(bin_.size());
    for (std::size_t i = bin_.size(); i-- > 0;)
      leaves_[i] = bin_[i].count > 0 ? 1u : leaves_[i + 1] + leaves_[bin_[i].first_or_right];
    wide_.clear();
    wide_.reserve(bin_.size() / 6 + 2);
    if (bin_[0].count > 0) {  // a leaf root: one wide node with one child
      const std::uint32_t only[1] = {0};
      emit(only, 1, 0);
    } else {
      const std::uint32_t two[2] = {1, bin_[0].first_or_right};
      emit(two, 2, 0);
    }
    return max_depth_;
  }

 private:
  static float half_area(const BinNode& n) {
    const float dx = n.bounds[3] - n.bounds[0], dy = n.bounds[4] - n.bounds[1],
                dz = n.bounds[5] - n.bounds[2];
    return dx * dy + dy * dz + dz * dx;
  }

  // Appends the wide node with the given binary children (opened further here).
  std::uint32_t emit(const std::uint32_t* first, int n, int depth) {
    std::uint32_t children[Bvh::kWidth];
    std::copy(first, first + n, children);
    while (n < Bvh::kWidth) {
      int best = -1;
      float best_area = -1.0f;
      for (int k = 0; k < n; ++k) {
        const BinNode& b = bin_[children[k]];
        if (b.count != 0) continue;
        // A subtree that fits in the slots left is opened first (whole: no node of a
        // few children below), else the largest box.
        const float score = leaves_[children[k]] <= static_cast<std::uint32_t>(Bvh::kWidth - n + 1)
                                ? kInf - static_cast<float>(leaves_[children[k]])
                                : half_area(b);
        if (score > best_area) {
          best_area = score;
          best = k;
        }
      }
      if (best < 0) break;
      const std::uint32_t opened = children[best];
      children[best] = opened + 1;
      children[n++] = bin_[opened].first_or_right;
    }
    constexpr std::size_t kMaxNodes = (std::size_t{1} << 32) / sizeof(Bvh::Node);
    if (wide_.size() >= kMaxNodes)
      throw InputError("mesh: too large for the BVH's 32-bit node offsets (more than " +
                       std::to_string(kMaxNodes) + " nodes)");
    const std::uint32_t index = static_cast<std::uint32_t>(wide_.size());
    wide_.emplace_back();
    {
      Bvh::Node& w = wide_[index];
      for (int c = 0; c < Bvh::kWidth; ++c) {
        for (int a = 0; a < 3; ++a) {
          w.bounds[a][c] = kInf;
          w.bounds[3 + a][c] = -kInf;
        }
        w.child[c] = Bvh::kEmpty;
        w.count[c] = 0;
      }
      for (std::uint32_t& p : w.pad) p = 0;
      for (int c = 0; c < n; ++c) {
        const BinNode& b = bin_[children[c]];
        for (int k = 0; k < 6; ++k) w.bounds[k][c] = b.bounds[k];
        if (b.count > 0) {
          w.child[c] = b.first_or_right;
          w.count[c] = static_cast<std::uint8_t>(b.count);
          max_depth_ = std::max(max_depth_, depth + 1);
        }
      }
    }
    for (int c = 0; c < n; ++c) {
      const BinNode& b = bin_[children[c]];
      if (b.count > 0) continue;
      const std::uint32_t two[2] = {children[c] + 1, b.first_or_right};
      const std::uint32_t child = emit(two, 2, depth + 1);
      // wide_ may have grown: index, not a reference
      wide_[index].child[c] = child * static_cast<std::uint32_t>(sizeof(Bvh::Node));
    }
    return index;
  }

  const DefaultInitVector<BinNode>& bin_;
  DefaultInitVector<Bvh::Node>& wide_;
  DefaultInitVector<std::uint32_t> leaves_;
  int max_depth_ = 0;
};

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

int collapse(const DefaultInitVector<BinNode>& bin, DefaultInitVector<Bvh::Node>* wide) {
  const int depth = Collapser(bin, wide).run();
  if (wide->capacity() - wide->size() > wide->size() / 8) wide->shrink_to_fit();
  return depth;
}

}  // namespace

Bvh::Bvh(const TriangleMesh& mesh, BvhOptions options) {
  if (options.max_leaf_size < 1 || options.max_leaf_size > 255)
    throw InputError("BvhOptions.max_leaf_size: expected 1..255, found " +
                     std::to_string(options.max_leaf_size));
  if (options.sah_bins < 2 || options.sah_bins > 64)
    throw InputError("BvhOptions.sah_bins: expected 2..64, found " +
                     std::to_string(options.sah_bins));
  const std::size_t num_vertices = mesh.vertices.size();
  if (mesh.faces.size() >= kNone)
    throw InputError("mesh: " + std::to_string(mesh.faces.size()) +
                     " faces: at most 2^32 - 2 supported");

  DefaultInitVector<PrimRef> refs;
  refs.reserve(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& face = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      if (face[k] >= num_vertices)
        throw InputError("mesh: face " + std::to_string(f) + ": vertex index " +
                         std::to_string(face[k]) + " >= " + std::to_string(num_vertices) +
                         " vertices");
    }
    const double* p[3] = {mesh.vertices[face[0]].data(), mesh.vertices[face[1]].data(),
                          mesh.vertices[face[2]].data()};
    if (!detail::triangle_usable(p[0], p[1], p[2])) continue;
    PrimRef ref;
    for (int a = 0; a < 3; ++a) {
      ref.lo[a] = round_down(std::min({p[0][a], p[1][a], p[2][a]}));
      ref.hi[a] = round_up(std::max({p[0][a], p[1][a], p[2][a]}));
    }
    ref.lo[3] = 0.0f;
    ref.hi[3] = std::bit_cast<float>(static_cast<std::uint32_t>(f));
    refs.push_back(ref);
  }
  if (refs.empty()) {
    leaf_of_face_.assign(mesh.faces.size(), kNone);
    return;
  }

  {
    DefaultInitVector<BinNode> bin_nodes;
    Builder(refs, bin_nodes, options.max_leaf_size, options.sah_bins).build();
    depth_ = collapse(bin_nodes, &nodes_);
  }

  // Each leaf's data (layout at the top), in the order of the nodes; the nodes' leaf
  // children then point at it instead of at the first slot.
  const std::size_t slots = refs.size();
  face_ids_.resize(slots);
  for (std::size_t i = 0; i < slots; ++i) face_ids_[i] = refs[i].id();
  // One pass finds each leaf's distinct vertices (in the nodes' order) by a search among
  // the leaf's own few, the next writes the leaves from what it found.
  const auto corners = std::make_unique_for_overwrite<std::uint16_t[]>(3 * slots);  // by slot
  // (16 words of slack: a small leaf's vertices are stored 16 at a time.)
  const auto leaf_vertices = std::make_unique_for_overwrite<std::uint32_t[]>(3 * slots + 16);
  std::vector<std::uint32_t> num_vertices_of_leaf;  // leaf by leaf (their vertices likewise)
  num_vertices_of_leaf.reserve(slots);
  std::size_t words = 0, num_leaf_vertices = 0;
  for (const Node& node : nodes_)
    for (int c = 0; c < kWidth; ++c) {
      if (node.count[c] == 0 || node.child[c] == kEmpty) continue;
      std::uint32_t* local = &leaf_vertices[num_leaf_vertices];
      std::uint32_t nv = 0;
      // Leaves come roughly in slot order: the faces a few slots on, fetched early.
      const std::size_t ahead = std::min<std::size_t>(node.child[c] + 16, slots - 1);
      __builtin_prefetch(&mesh.faces[face_ids_[ahead]]);
      __builtin_prefetch(&mesh.faces[face_ids_[std::max<std::size_t>(ahead, 2) - 2]]);
      const std::uint32_t first = node.child[c], end = first + node.count[c];
      if (node.count[c] <= kSmallLeaf) {
        VertexSet16 set;
        for (std::uint32_t i = first; i < end; ++i)
          for (int k = 0; k < 3; ++k)
            corners[3 * i + k] = static_cast<std::uint16_t>(set.find_or_add(mesh.faces[face_ids_[i]][k]));
        set.store(local);
        nv = set.size();
      } else {
        for (std::uint32_t i = first; i < end; ++i)
          for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = mesh.faces[face_ids_[i]][k];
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
  leaf_data_.resize(words + 1);
  leaf_data_[words] = 0.0;
  leaf_of_face_.assign(mesh.faces.size(), kNone);
  std::size_t at = 0, leaf = 0;
  const std::uint32_t* vertex = leaf_vertices.get();
  for (Node& node : nodes_)
    for (int c = 0; c < kWidth; ++c) {
      if (node.count[c] == 0 || node.child[c] == kEmpty) continue;
      const std::uint32_t first = node.child[c], count = node.count[c];
      const std::size_t nv = num_vertices_of_leaf[leaf++];
      const std::size_t header = leaf_header_words(count);
      auto* bytes = reinterpret_cast<unsigned char*>(&leaf_data_[at]);
      std::fill_n(&leaf_data_[at], header, 0.0);  // (resize left the words unwritten)
      std::memcpy(bytes, &first, 4);
      std::memcpy(bytes + 4, &count, 4);
      for (std::uint32_t k = 0; k < count; ++k)  // lanes past count and padding stay 0
        for (int j = 0; j < 3; ++j) {
          const auto offset = static_cast<std::uint16_t>(3 * corners[3 * (first + k) + j]);
          std::memcpy(bytes + 8 + kLeafGroupBytes * (k / 4) + 8 * j + 2 * (k % 4), &offset, 2);
        }
      double* v = &leaf_data_[at + header];
      for (std::size_t k = 0; k < nv; ++k)
        for (int a = 0; a < 3; ++a) v[3 * k + a] = mesh.vertices[vertex[k]][a];
      vertex += nv;
      for (std::uint32_t i = first; i < first + count; ++i)
        leaf_of_face_[face_ids_[i]] = static_cast<std::uint32_t>(at);
      node.child[c] = static_cast<std::uint32_t>(at);
      at += header + 3 * nv;
    }
}

std::optional<Hit> Bvh::first_hit(const Ray& ray, std::uint32_t* hint) const {
  detail::PreparedRay r;
  if (!detail::prepare_ray(ray, &r)) return std::nullopt;
  Nearest best;
  best.t = r.t_max;
  const double* data = leaf_data_.data();
  const std::uint32_t* ids = face_ids_.data();
  if (hint != nullptr && *hint < leaf_of_face_.size() && leaf_of_face_[*hint] != kNone) {
    const LeafView leaf(data, leaf_of_face_[*hint]);
    for (std::uint32_t k = 0; k < leaf.count; ++k)
      if (ids[leaf.first_slot + k] == *hint) test_triangle(r, leaf, k, ids, &best);
  }
  if (!nodes_.empty()) {
    WideRay w;
    make_wide_ray(r, &w);
    if (w.r.t_min >= 0.0f)
      nearest_isa<true>(nodes_.data(), w, data, ids, r, &best);
    else
      nearest_isa<false>(nodes_.data(), w, data, ids, r, &best);
  }
  if (best.id == kNone) return std::nullopt;
  if (hint != nullptr) *hint = best.id;
  return detail::make_hit(ray, r, best.hit, best.id);
}

std::vector<Hit> Bvh::all_hits(const Ray& ray) const {
  std::vector<Hit> hits;
  detail::PreparedRay r;
  if (!detail::prepare_ray(ray, &r)) return hits;
  double t_max = r.t_max;
  traverse(nodes_, leaf_data_.data(), r, &t_max, [&](std::uint32_t ref, std::uint32_t count) {
    const LeafView leaf(leaf_data_.data(), ref);
    for (std::uint32_t k = 0; k < count; ++k) {
      detail::Candidate c;
      if (detail::intersect(r, leaf.corner(k, 0), leaf.corner(k, 1), leaf.corner(k, 2), t_max,
                            &c))
        hits.push_back(detail::make_hit(ray, r, c, face_ids_[leaf.first_slot + k]));
    }
  });
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
    return a.t < b.t || (a.t == b.t && a.triangle < b.triangle);
  });
  return hits;
}

std::span<const std::uint32_t> Bvh::leaf_faces(const Node& node, int c) const {
  const LeafView leaf(leaf_data_.data(), node.child[c]);
  return {face_ids_.data() + leaf.first_slot, leaf.count};
}

void Bvh::first_hits(std::span<const Ray> rays, std::span<std::optional<Hit>> hits,
                     int threads) const {
  if (hits.size() != rays.size())
    throw InputError("Bvh::first_hits: hits.size() " + std::to_string(hits.size()) +
                     " != rays.size() " + std::to_string(rays.size()));
  // Chunks of consecutive rays: coherent rays share cache lines within a chunk. No hint:
  // in the BVH it saves no traversal and costs a triangle test.
  constexpr std::size_t kChunk = 256;
  parallel_for(rays.size(), threads > 0 ? static_cast<unsigned>(threads) : 0u, kChunk,
               [&](std::size_t i) { hits[i] = first_hit(rays[i]); });
}

std::size_t Bvh::num_triangles() const { return face_ids_.size(); }

std::size_t Bvh::num_nodes() const { return nodes_.size(); }

std::size_t Bvh::memory_bytes() const {
  return allocated_bytes(nodes_) + allocated_bytes(leaf_data_) +
         allocated_bytes(face_ids_) + allocated_bytes(leaf_of_face_);
}

namespace detail {

bool force_bvh_isa(BvhIsa isa) {
  if (!isa_supported(isa)) return false;
  g_isa.store(isa, std::memory_order_relaxed);
  return true;
}

BvhIsa bvh_isa() { return g_isa.load(std::memory_order_relaxed); }

BvhIsa best_bvh_isa() { return best_isa(); }

}  // namespace detail
}  // namespace aimpath::raycast
