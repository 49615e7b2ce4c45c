// BVH: binned SAH build, depth-first 32-byte nodes, conservative float box test, and the
// double watertight triangle test of watertight.hpp in the leaves.
#include "aimpath/raycast/bvh.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <system_error>
#include <thread>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "aimpath/core/error.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr float kInf = std::numeric_limits<float>::infinity();

// Below this depth the build follows the SAH; deeper, it splits at the centroid median,
// so the depth is at most kSahDepth + 32 and the fixed traversal stack cannot overflow.
constexpr int kSahDepth = 48;
constexpr int kStackSize = 128;
static_assert(kStackSize > kSahDepth + 32);

// SAH costs relative to one box test: the double triangle test with its indirect vertex
// loads costs about two.
constexpr float kTraversalCost = 1.0f;
constexpr float kTriangleCost = 2.0f;

static_assert(sizeof(Bvh::Node) == 32);

// The next float towards +inf / -inf, for finite x (cheaper than std::nextafter).
float next_up(float x) {
  if (x == 0.0f) return std::numeric_limits<float>::denorm_min();
  const auto bits = std::bit_cast<std::uint32_t>(x);
  return std::bit_cast<float>(x > 0.0f ? bits + 1 : bits - 1);
}

float next_down(float x) { return -next_up(-x); }

// double -> float rounded down / up (±inf beyond the float range).
float round_down(double x) {
  const float f = static_cast<float>(x);
  return (static_cast<double>(f) > x && std::isfinite(f)) ? next_down(f) : f;
}

float round_up(double x) {
  const float f = static_cast<float>(x);
  return (static_cast<double>(f) < x && std::isfinite(f)) ? next_up(f) : f;
}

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
struct Bin {
  Box box;
  std::uint32_t count = 0;
};

class Builder {
 public:
  Builder(detail::HugeVector<PrimRef>& refs, detail::HugeVector<Bvh::Node>& nodes,
          int max_leaf, int bins)
      : refs_(refs), nodes_(nodes), max_leaf_(max_leaf), bins_(bins) {}

  int build() {
    // About 1.15 nodes per triangle with leaves of up to 4 on meshes; soups need more and
    // grow the array (shrunk again after the build).
    nodes_.reserve(refs_.size() + refs_.size() / 4 + 1);
    Box box, centroids;
    for (const PrimRef& p : refs_) {
      box.grow(p.lo, p.hi);
      alignas(16) const float c[4] = {p.centroid(0), p.centroid(1), p.centroid(2), 0.0f};
      centroids.grow(c, c);
    }
    recurse(0, static_cast<std::uint32_t>(refs_.size()), box, centroids, 0);
    return max_depth_;
  }

 private:
  struct Split {
    std::uint32_t mid;  // end: make a leaf
    Box box[2];         // bounds and centroid bounds of the two sides
    Box centroids[2];
  };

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

    // One pass bins the centroids along all three axes. Small nodes get fewer bins: the
    // per-node cost of the sweep then stays proportional to the primitives.
    const int num_bins = static_cast<int>(std::clamp<std::uint32_t>(n, 2, bins_));
    auto& bins = bins_scratch_;
    float scale[3] = {0.0f, 0.0f, 0.0f};
    for (int a = 0; a < 3; ++a) {
      const float extent = centroids.hi[a] - centroids.lo[a];
      scale[a] = extent > 0.0f ? static_cast<float>(num_bins) * (1.0f - 1e-6f) / extent : 0.0f;
      for (int b = 0; b < num_bins; ++b) bins[a][b] = Bin{};
    }
#if defined(__SSE2__)
    {
      // Lane 3 of hi carries the face index: masked off before any arithmetic.
      const __m128 mask = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
      const __m128 c_lo = _mm_set_ps(0.0f, centroids.lo[2], centroids.lo[1], centroids.lo[0]);
      const __m128 c_scale = _mm_set_ps(0.0f, scale[2], scale[1], scale[0]);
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
          ++bin.count;
        }
      }
    }
#else
    for (std::uint32_t i = begin; i < end; ++i) {
      const PrimRef& p = refs_[i];
      for (int a = 0; a < 3; ++a) {
        Bin& bin = bins[a][bin_of(p.centroid(a), centroids.lo[a], scale[a], num_bins)];
        bin.box.grow(p.lo, p.hi);
        ++bin.count;
      }
    }
#endif

    float best_cost = kInf;
    int best_axis = -1, best_bin = 0;
    float right_area[64];
    std::uint32_t right_count[64];
    for (int a = 0; a < 3; ++a) {
      if (scale[a] == 0.0f) continue;
      Box acc;
      std::uint32_t count = 0;
      for (int b = num_bins - 1; b > 0; --b) {
        acc.grow(bins[a][b].box);
        count += bins[a][b].count;
        right_area[b] = acc.half_area();
        right_count[b] = count;
      }
      acc = Box{};
      count = 0;
      for (int b = 0; b < num_bins - 1; ++b) {
        acc.grow(bins[a][b].box);
        count += bins[a][b].count;
        if (count == 0 || right_count[b + 1] == 0) continue;
        const float cost = acc.half_area() * static_cast<float>(count) +
                           right_area[b + 1] * static_cast<float>(right_count[b + 1]);
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = a;
          best_bin = b;
        }
      }
    }
    const float area = box.half_area();
    const float leaf_cost = kTriangleCost * static_cast<float>(n);
    const float split_cost =
        area > 0.0f ? kTraversalCost + kTriangleCost * best_cost / area : kInf;
    if (n <= static_cast<std::uint32_t>(max_leaf_) && leaf_cost <= split_cost) return;
    if (best_axis < 0) return median_split(begin, end, widest, s);

    // Partition by bin, gathering each side's centroid bounds on the way (the boxes come
    // from the bins).
    const int a = best_axis;
    const float lo = centroids.lo[a];
    std::uint32_t mid = begin;
#if defined(__SSE2__)
    {
      // Branch-free Lomuto partition: the side of a primitive is a coin toss to the
      // branch predictor, so every element is swapped and the side selects by mask.
      const __m128 mask = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
      const __m128 inf = _mm_set1_ps(kInf), minus_inf = _mm_set1_ps(-kInf);
      __m128 lo0 = inf, hi0 = minus_inf, lo1 = inf, hi1 = minus_inf;
      for (std::uint32_t i = begin; i < end; ++i) {
        const PrimRef p = refs_[i];
        const __m128 c =
            _mm_add_ps(_mm_load_ps(p.lo), _mm_and_ps(_mm_load_ps(p.hi), mask));
        alignas(16) float cs[4];
        _mm_store_ps(cs, c);
        const bool left = bin_of(cs[a], lo, scale[a], num_bins) <= best_bin;
        const __m128 m = _mm_castsi128_ps(_mm_set1_epi32(left ? -1 : 0));
        lo0 = _mm_min_ps(lo0, _mm_or_ps(_mm_and_ps(m, c), _mm_andnot_ps(m, inf)));
        hi0 = _mm_max_ps(hi0, _mm_or_ps(_mm_and_ps(m, c), _mm_andnot_ps(m, minus_inf)));
        lo1 = _mm_min_ps(lo1, _mm_or_ps(_mm_andnot_ps(m, c), _mm_and_ps(m, inf)));
        hi1 = _mm_max_ps(hi1, _mm_or_ps(_mm_andnot_ps(m, c), _mm_and_ps(m, minus_inf)));
        refs_[i] = refs_[mid];
        refs_[mid] = p;
        mid += left ? 1u : 0u;
      }
      s->centroids[0].grow(lo0, hi0);
      s->centroids[1].grow(lo1, hi1);
    }
#else
    for (std::uint32_t i = begin; i < end; ++i) {
      const PrimRef& p = refs_[i];
      const float c[4] = {p.centroid(0), p.centroid(1), p.centroid(2), 0.0f};
      const bool left = bin_of(c[a], lo, scale[a], num_bins) <= best_bin;
      s->centroids[left ? 0 : 1].grow(c, c);
      std::swap(refs_[i], refs_[mid]);
      mid += left ? 1u : 0u;
    }
#endif
    s->mid = mid;
    if (s->mid == begin || s->mid == end) {
      s->centroids[0] = s->centroids[1] = Box{};
      return median_split(begin, end, widest, s);
    }
    for (int b = 0; b < num_bins; ++b) s->box[b <= best_bin ? 0 : 1].grow(bins[a][b].box);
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

  detail::HugeVector<PrimRef>& refs_;
  detail::HugeVector<Bvh::Node>& nodes_;
  int max_leaf_;
  int bins_;
  int max_depth_ = 0;
  Bin bins_scratch_[3][64];  // used by one split() at a time, before recursing
};

// The ray's data for the float box test, made conservative — a box that holds a hit is
// never culled:
// - the float origin is moved one float step past the double origin, towards the near
//   plane for near-plane distances and away for far-plane ones: rounding the origin
//   never shrinks a slab, and b − origin is never 0 for a plane b at or beyond the
//   origin, so a ray lying in a box face (d = 0, o = b: vertical rays through grid
//   vertices) gets (b − o)·(1/d) = ±inf, i.e. the whole line, not 0·inf; the sign of
//   every distance is then exact;
// - the relative error of subtraction, reciprocal and product (< 4 float ulps) is
//   covered by kBoxSlack: when t_min >= 0 only non-negative distances matter, so the
//   reciprocal is shrunk by (1 − kBoxSlack) for near planes and grown by (1 + kBoxSlack)
//   for far planes (no extra work per box); otherwise (a line, t_min < 0) the entry and
//   exit are widened by kBoxSlack·|t| per box;
// - a NaN (0·inf, only for a box face exactly one float step outside the origin) is
//   dropped by the min/max order, which leaves that axis unbounded.
// Direction components below 2^-127 of the largest (inverse beyond float) are clamped.
constexpr float kBoxSlack = 0x1p-20f;

struct BoxRay {
  float org_near[3];
  float org_far[3];
  float inv_near[3];
  float inv_far[3];
  float t_min;
  unsigned signs = 0;  // bit a set: direction[a] negative (sign bit, so -0 counts)
};

BoxRay make_box_ray(const detail::PreparedRay& r) {
  constexpr float kFloatMax = std::numeric_limits<float>::max();
  const bool non_negative = r.t_min >= 0.0;
  BoxRay b;
  for (int a = 0; a < 3; ++a) {
    const bool negative = std::signbit(r.dir[a]);
    float inv = kInf;
    if (r.dir[a] != 0.0) {
      const double inv_d = 1.0 / std::abs(r.dir[a]);
      inv = inv_d < kFloatMax ? static_cast<float>(inv_d) : kFloatMax;
    }
    const float inv_near = non_negative ? inv * (1.0f - kBoxSlack) : inv;
    const float inv_far = non_negative ? inv * (1.0f + kBoxSlack) : inv;
    b.inv_near[a] = negative ? -inv_near : inv_near;
    b.inv_far[a] = negative ? -inv_far : inv_far;
    const float up = next_up(round_up(r.org[a]));
    const float down = next_down(round_down(r.org[a]));
    b.org_near[a] = negative ? down : up;
    b.org_far[a] = negative ? up : down;
    b.signs |= negative ? (1u << a) : 0u;
  }
  b.t_min = round_down(r.t_min);
  return b;
}

// Entry distance of the node's box (lowered by the slack), or +inf when the ray misses
// it within [t_min, t_max]; t_max already rounded up. kSigns = BoxRay::signs.
template <unsigned kSigns, bool kNonNegative>
[[gnu::always_inline]] inline float box_entry(const Bvh::Node& node, const BoxRay& r, float t_max) {
  constexpr int kNear0 = (kSigns & 1u) ? 3 : 0, kFar0 = (kSigns & 1u) ? 0 : 3;
  constexpr int kNear1 = (kSigns & 2u) ? 4 : 1, kFar1 = (kSigns & 2u) ? 1 : 4;
  constexpr int kNear2 = (kSigns & 4u) ? 5 : 2, kFar2 = (kSigns & 4u) ? 2 : 5;
  const float* b = node.bounds;
  const float n0 = (b[kNear0] - r.org_near[0]) * r.inv_near[0];
  const float n1 = (b[kNear1] - r.org_near[1]) * r.inv_near[1];
  const float n2 = (b[kNear2] - r.org_near[2]) * r.inv_near[2];
  const float f0 = (b[kFar0] - r.org_far[0]) * r.inv_far[0];
  const float f1 = (b[kFar1] - r.org_far[1]) * r.inv_far[1];
  const float f2 = (b[kFar2] - r.org_far[2]) * r.inv_far[2];
  // std::max(acc, x) returns acc when x is NaN: the accumulator comes first.
  float entry = std::max(std::max(std::max(r.t_min, n0), n1), n2);
  float exit = std::min(std::min(std::min(t_max, f0), f1), f2);
  if constexpr (!kNonNegative) {
    entry -= kBoxSlack * std::abs(entry);
    exit += kBoxSlack * std::abs(exit);
  }
  // An infinite entry or exit of the wrong sign gives NaN in the widening, which
  // compares false: the box is never reached.
  return entry <= exit ? entry : kInf;
}

inline float t_max_for_boxes(double t_max, bool non_negative) {
  const float t = round_up(t_max);
  return non_negative ? t : t + kBoxSlack * std::abs(t);
}

// Depth-first traversal, nearer child first; leaf(first, count) may lower *t_max.
template <unsigned kSigns, bool kNonNegative, class Leaf>
void traverse_octant(const Bvh::Node* nodes, const BoxRay& r, double* t_max, Leaf& leaf) {
  float t_max_f = t_max_for_boxes(*t_max, kNonNegative);
  if (box_entry<kSigns, kNonNegative>(nodes[0], r, t_max_f) == kInf) return;
  std::uint32_t stack_node[kStackSize];
  float stack_entry[kStackSize];
  int sp = 0;
  std::uint32_t current = 0;
  for (;;) {
    const Bvh::Node& node = nodes[current];
    if (node.count == 0) {
      const std::uint32_t left = current + 1;
      const std::uint32_t right = node.first_or_right;
      const float t_left = box_entry<kSigns, kNonNegative>(nodes[left], r, t_max_f);
      const float t_right = box_entry<kSigns, kNonNegative>(nodes[right], r, t_max_f);
      const bool left_first = t_left <= t_right;
      const float t_near = left_first ? t_left : t_right;
      const float t_far = left_first ? t_right : t_left;
      if (t_near != kInf) {
        const std::uint32_t far = left_first ? right : left;
        current = left_first ? left : right;
        if (t_far != kInf) {
          stack_node[sp] = far;
          stack_entry[sp++] = t_far;
        }
        continue;
      }
    } else {
      const double before = *t_max;
      leaf(node.first_or_right, node.count);
      if (*t_max != before) t_max_f = t_max_for_boxes(*t_max, kNonNegative);
    }
    for (;;) {  // pop the next box still within reach
      if (sp == 0) return;
      --sp;
      if (stack_entry[sp] <= t_max_f) {
        current = stack_node[sp];
        break;
      }
    }
  }
}

// Dispatch to the traversal compiled for the ray's octant (near/far planes fixed).
template <class Leaf>
void traverse(const detail::HugeVector<Bvh::Node>& nodes, const BoxRay& r, double* t_max,
              Leaf&& leaf) {
  if (nodes.empty()) return;
  const Bvh::Node* n = nodes.data();
  const bool non_negative = r.t_min >= 0.0f;
  switch (r.signs | (non_negative ? 8u : 0u)) {
    case 0: return traverse_octant<0, false>(n, r, t_max, leaf);
    case 1: return traverse_octant<1, false>(n, r, t_max, leaf);
    case 2: return traverse_octant<2, false>(n, r, t_max, leaf);
    case 3: return traverse_octant<3, false>(n, r, t_max, leaf);
    case 4: return traverse_octant<4, false>(n, r, t_max, leaf);
    case 5: return traverse_octant<5, false>(n, r, t_max, leaf);
    case 6: return traverse_octant<6, false>(n, r, t_max, leaf);
    case 7: return traverse_octant<7, false>(n, r, t_max, leaf);
    case 8: return traverse_octant<0, true>(n, r, t_max, leaf);
    case 9: return traverse_octant<1, true>(n, r, t_max, leaf);
    case 10: return traverse_octant<2, true>(n, r, t_max, leaf);
    case 11: return traverse_octant<3, true>(n, r, t_max, leaf);
    case 12: return traverse_octant<4, true>(n, r, t_max, leaf);
    case 13: return traverse_octant<5, true>(n, r, t_max, leaf);
    case 14: return traverse_octant<6, true>(n, r, t_max, leaf);
    default: return traverse_octant<7, true>(n, r, t_max, leaf);
  }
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

  detail::HugeVector<PrimRef> refs;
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
    slot_of_face_.assign(mesh.faces.size(), kNone);
    return;
  }

  depth_ = Builder(refs, nodes_, options.max_leaf_size, options.sah_bins).build();
  if (nodes_.capacity() - nodes_.size() > nodes_.size() / 8) nodes_.shrink_to_fit();

  // Triangles in leaf order; vertices renumbered in first-use order so a leaf's vertices
  // lie close together in memory.
  std::vector<std::uint32_t> new_index(num_vertices, kNone);
  faces_.resize(refs.size());
  face_ids_.resize(refs.size());
  slot_of_face_.assign(mesh.faces.size(), kNone);
  vertices_.reserve(std::min(num_vertices, 3 * refs.size()));
  for (std::size_t i = 0; i < refs.size(); ++i) {
    const Face& face = mesh.faces[refs[i].id()];
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& ni = new_index[face[k]];
      if (ni == kNone) {
        ni = static_cast<std::uint32_t>(vertices_.size());
        const Vec3& p = mesh.vertices[face[k]];
        vertices_.push_back(Vertex{{p.x(), p.y(), p.z()}});
      }
      faces_[i][k] = ni;
    }
    face_ids_[i] = refs[i].id();
    slot_of_face_[refs[i].id()] = static_cast<std::uint32_t>(i);
  }
  vertices_.shrink_to_fit();
}

namespace {

// The nearest hit so far; t in the prepared ray's units.
struct Nearest {
  double t;
  std::uint32_t id = kNone;
  detail::Candidate hit{};
};

[[gnu::always_inline]] inline void test_triangle(const detail::PreparedRay& r,
                                                 const Bvh::Vertex* vertices,
                                                 const std::array<std::uint32_t, 3>& face,
                                                 std::uint32_t id, Nearest* best) {
  detail::Candidate c;
  if (detail::intersect(r, vertices[face[0]].p, vertices[face[1]].p, vertices[face[2]].p,
                        best->t, &c) &&
      detail::nearer(c.t, id, best->t, best->id)) {
    best->hit = c;
    best->t = c.t;
    best->id = id;
  }
}

}  // namespace

std::optional<Hit> Bvh::first_hit(const Ray& ray, std::uint32_t* hint) const {
  detail::PreparedRay r;
  if (!detail::prepare_ray(ray, &r)) return std::nullopt;
  Nearest best;
  best.t = r.t_max;
  const Vertex* vertices = vertices_.data();
  const std::array<std::uint32_t, 3>* faces = faces_.data();
  const std::uint32_t* ids = face_ids_.data();
  if (hint != nullptr && *hint < slot_of_face_.size() && slot_of_face_[*hint] != kNone) {
    const std::uint32_t slot = slot_of_face_[*hint];
    test_triangle(r, vertices, faces[slot], ids[slot], &best);
  }
  const BoxRay box_ray = make_box_ray(r);
  traverse(nodes_, box_ray, &best.t, [&](std::uint32_t first, std::uint32_t count) {
    for (std::uint32_t i = first; i < first + count; ++i)
      test_triangle(r, vertices, faces[i], ids[i], &best);
  });
  if (best.id == kNone) return std::nullopt;
  if (hint != nullptr) *hint = best.id;
  return detail::make_hit(ray, r, best.hit, best.id);
}

std::vector<Hit> Bvh::all_hits(const Ray& ray) const {
  std::vector<Hit> hits;
  detail::PreparedRay r;
  if (!detail::prepare_ray(ray, &r)) return hits;
  double t_max = r.t_max;
  const BoxRay box_ray = make_box_ray(r);
  traverse(nodes_, box_ray, &t_max, [&](std::uint32_t first, std::uint32_t count) {
    for (std::uint32_t i = first; i < first + count; ++i) {
      const auto& f = faces_[i];
      detail::Candidate c;
      if (detail::intersect(r, vertices_[f[0]].p, vertices_[f[1]].p, vertices_[f[2]].p,
                            t_max, &c))
        hits.push_back(detail::make_hit(ray, r, c, face_ids_[i]));
    }
  });
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
    return a.t < b.t || (a.t == b.t && a.triangle < b.triangle);
  });
  return hits;
}

void Bvh::first_hits(std::span<const Ray> rays, std::span<std::optional<Hit>> hits,
                     int threads) const {
  if (hits.size() != rays.size())
    throw InputError("Bvh::first_hits: hits.size() " + std::to_string(hits.size()) +
                     " != rays.size() " + std::to_string(rays.size()));
  // Chunks of consecutive rays, handed out by an atomic counter: coherent rays share
  // cache lines within a chunk, and a slow chunk never holds the other threads up. No
  // hint: in the BVH it saves no traversal and costs a triangle test (bench_raycast).
  constexpr std::size_t kChunk = 256;
  const std::size_t num_chunks = (rays.size() + kChunk - 1) / kChunk;
  std::atomic<std::size_t> next_chunk{0};
  auto work = [&] {
    for (;;) {
      const std::size_t chunk = next_chunk.fetch_add(1, std::memory_order_relaxed);
      if (chunk >= num_chunks) return;
      const std::size_t end = std::min(rays.size(), (chunk + 1) * kChunk);
      for (std::size_t i = chunk * kChunk; i < end; ++i) hits[i] = first_hit(rays[i]);
    }
  };
  std::size_t workers =
      threads > 0 ? static_cast<std::size_t>(threads)
                  : std::max<std::size_t>(1, std::thread::hardware_concurrency());
  workers = std::min(workers, std::max<std::size_t>(1, num_chunks));
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  try {
    for (std::size_t k = 1; k < workers; ++k) pool.emplace_back(work);
  } catch (const std::system_error&) {
    // No more threads to be had: the chunks are shared out among those that started.
  }
  work();
  for (std::thread& t : pool) t.join();
}

std::size_t Bvh::num_triangles() const { return faces_.size(); }

std::size_t Bvh::num_nodes() const { return nodes_.size(); }

namespace {

// Bytes a HugeVector holds from the heap: large blocks are whole 2 MiB pages.
template <class T>
std::size_t allocated_bytes(const detail::HugeVector<T>& v) {
  constexpr std::size_t kHuge = detail::HugePageAllocator<T>::kHuge;
  const std::size_t bytes = v.capacity() * sizeof(T);
  return bytes < kHuge ? bytes : (bytes + kHuge - 1) / kHuge * kHuge;
}

}  // namespace

std::size_t Bvh::memory_bytes() const {
  return allocated_bytes(nodes_) + allocated_bytes(vertices_) + allocated_bytes(faces_) +
         allocated_bytes(face_ids_) + allocated_bytes(slot_of_face_);
}

namespace detail {

void advise_huge_pages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  madvise(p, bytes, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace detail
}  // namespace aimpath::raycast
