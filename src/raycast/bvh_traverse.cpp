// The BVH's queries: the wide traversal (bvh_traverse.inc, compiled once per instruction
// set), the choice among them at run time, and first_hit / all_hits / first_hits.
// Conservative float box tests of a node's eight children at once (AVX-512 or AVX2 when
// the CPU has it, else two SSE halves, or plain C++); each leaf's triangles tested with the
// double watertight test of watertight.hpp (four at a time with AVX2 / AVX-512, the same
// operations, so the same bits). Everything the traversal inlines is in this one
// translation unit.
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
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
#include "aimpath/raycast/bvh.hpp"
#include "box_ray.hpp"
#include "bvh_isa.hpp"
#include "bvh_leaf.hpp"
#include "bvh_node.hpp"
#include "float_round.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {
namespace {

using detail::kInf;
using detail::kNone;
using detail::kStackSize;
using detail::kLeafGroupBytes;
using detail::LeafView;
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
  constexpr std::ptrdiff_t kRowBytes = sizeof(BvhNode::bounds[0]);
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
  static int row(std::ptrdiff_t b) { return static_cast<int>(b / sizeof(BvhNode::bounds[0])); }
};

// (The rows from a table: cheaper than computing them axis by axis in the set-up.)
[[gnu::always_inline]] inline void make_wide_ray(const detail::PreparedRay& r, WideRay* w) {
  make_box_ray(r, &w->r);
  w->rows = kBoundsRows[w->r.signs];
}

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
// corners picked out of whole vertices by permutes instead of gathered (gathers are slow
// on AMD Zen 4). The box test keeps AVX2's compare and movemask rather than a mask
// compare and kmov (measured faster; docs/performance.md).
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
void traverse_isa(const BvhNode* nodes, const double* data, const WideRay& w, double* t_max,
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
void nearest_isa(const BvhNode* nodes, const WideRay& w, const double* data,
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
void traverse(const DefaultInitVector<BvhNode>& nodes, const double* data,
              const detail::PreparedRay& r, double* t_max, Leaf&& leaf) {
  if (nodes.empty()) return;
  WideRay w;
  make_wide_ray(r, &w);
  if (w.r.t_min >= 0.0f) return traverse_isa<true>(nodes.data(), data, w, t_max, leaf);
  traverse_isa<false>(nodes.data(), data, w, t_max, leaf);
}

}  // namespace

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
