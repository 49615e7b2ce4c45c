// The binary tree of the BVH: binned SAH (Wald 2007) over the triangles' float boxes, one
// thread. Nodes above kOneAxisAbove triangles bin along their widest centroid axis only;
// deeper than kSahDepth levels the split is the centroid median (the depth bound,
// bvh_node.hpp).
#include <algorithm>
#include <bit>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "bvh_build.hpp"
#include "float_round.hpp"

namespace aimpath::raycast::detail {
namespace {

// SAH costs of the binary build, relative to one triangle test: a high traversal cost
// makes leaves of up to max_leaf_size triangles (tested four at a time) instead of many
// small ones, so fewer, fuller wide nodes and faster rays (docs/performance.md).
constexpr float kTraversalCost = 3.0f;
constexpr float kTriangleCost = 1.0f;

// Nodes with more triangles than this bin along their widest axis only.
constexpr std::uint32_t kOneAxisAbove = 64;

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
  // build's time goes: binning one axis there saves much of the work and barely changes
  // the SAH cost of the split). Small nodes get fewer bins: the per-node cost of the
  // sweep then stays proportional to the primitives.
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

}  // namespace

int build_binary_tree(DefaultInitVector<PrimRef>& refs, DefaultInitVector<BinNode>& nodes,
                      int max_leaf, int bins) {
  return Builder(refs, nodes, max_leaf, bins).build();
}

}  // namespace aimpath::raycast::detail
