// The wide BVH traversal, included by bvh_traverse.cpp three times: once for the baseline
// target (SSE box test, or the plain C++ one), once under #pragma GCC target("avx2,fma")
// with AIMPATH_BVH_AVX2 defined (one 8-lane box test), once under
// target("avx2,fma,avx512f,avx512vl,avx512bw,avx512dq") with AIMPATH_BVH_AVX512 defined
// too (the leaf's corners by permutes, without gathers). Private to src/raycast; needs
// BoxRay, WideRay, StackEntry, LeafView, Nearest, test_triangle, kBoxSlack, kInf,
// kStackSize, kLeafGroupBytes, t_max_for_boxes from bvh_traverse.cpp and its headers.
// (No #pragma once: included once per instruction set, each in its own namespace.)

// maxps / minps of one lane: the second operand when either is NaN.
inline float maxps(float a, float b) { return a > b ? a : b; }
inline float minps(float a, float b) { return a < b ? a : b; }

// Entry distances of a node's eight child boxes (lowered by the slack); the result has
// bit c set when the ray meets box c within [t_min, t_max_f]. The lane arithmetic is the
// scalar test of one box (maxps and minps above, lane by lane as the instructions do).
// The three distances and t_min are reduced as a tree (two steps, not three, on the
// critical path of the traversal): a NaN distance (0 · inf, see make_box_ray) either is
// dropped or drops its partner, and the last step, whose second operand holds t_min
// (t_max_f) and so is never NaN, never returns NaN; a distance dropped only lowers the
// entry (raises the exit), so no box that holds a hit is culled. An infinite entry or
// exit of the wrong sign gives NaN in the widening, which compares false (cmple /
// _CMP_LE_OQ are false on NaN). kSimd false: plain C++ lane by lane (the reference for
// the SIMD paths, and the path on targets without SSE).
template <bool kNonNegative, bool kSimd>
[[gnu::always_inline]] inline unsigned child_entries(const BvhNode& node, const WideRay& w,
                                                     float t_max_f, float* entry_out) {
  const BoxRay& r = w.r;
#if defined(AIMPATH_BVH_AVX2)
  static_assert(kSimd);
  const char* bounds = reinterpret_cast<const char*>(node.bounds);
  auto plane = [&](std::ptrdiff_t row_bytes, float org, float inv) {
    const float* row = reinterpret_cast<const float*>(bounds + row_bytes);
    return _mm256_mul_ps(_mm256_sub_ps(_mm256_load_ps(row), _mm256_set1_ps(org)),
                         _mm256_set1_ps(inv));
  };
  const __m256 n0 = plane(w.rows.near_bytes[0], r.org_near[0], r.inv_near[0]);
  const __m256 n1 = plane(w.rows.near_bytes[1], r.org_near[1], r.inv_near[1]);
  const __m256 n2 = plane(w.rows.near_bytes[2], r.org_near[2], r.inv_near[2]);
  const __m256 f0 = plane(w.rows.far_bytes[0], r.org_far[0], r.inv_far[0]);
  const __m256 f1 = plane(w.rows.far_bytes[1], r.org_far[1], r.inv_far[1]);
  const __m256 f2 = plane(w.rows.far_bytes[2], r.org_far[2], r.inv_far[2]);
  __m256 entry = _mm256_max_ps(_mm256_max_ps(n0, n1), _mm256_max_ps(n2, _mm256_set1_ps(r.t_min)));
  __m256 exit = _mm256_min_ps(_mm256_min_ps(f0, f1), _mm256_min_ps(f2, _mm256_set1_ps(t_max_f)));
  if constexpr (!kNonNegative) {
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 slack = _mm256_set1_ps(kBoxSlack);
    entry = _mm256_sub_ps(entry, _mm256_mul_ps(slack, _mm256_and_ps(entry, abs_mask)));
    exit = _mm256_add_ps(exit, _mm256_mul_ps(slack, _mm256_and_ps(exit, abs_mask)));
  }
  _mm256_store_ps(entry_out, entry);
  return static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(entry, exit, _CMP_LE_OQ)));
#else
#if defined(__SSE2__)
  if constexpr (kSimd) {
    unsigned mask = 0;
    for (int half = 0; half < 2; ++half) {
      const int o = 4 * half;
      const char* bounds = reinterpret_cast<const char*>(node.bounds);
      auto plane = [&](std::ptrdiff_t row_bytes, float org, float inv) {
        const float* row = reinterpret_cast<const float*>(bounds + row_bytes) + o;
        return _mm_mul_ps(_mm_sub_ps(_mm_load_ps(row), _mm_set1_ps(org)), _mm_set1_ps(inv));
      };
      const __m128 n0 = plane(w.rows.near_bytes[0], r.org_near[0], r.inv_near[0]);
      const __m128 n1 = plane(w.rows.near_bytes[1], r.org_near[1], r.inv_near[1]);
      const __m128 n2 = plane(w.rows.near_bytes[2], r.org_near[2], r.inv_near[2]);
      const __m128 f0 = plane(w.rows.far_bytes[0], r.org_far[0], r.inv_far[0]);
      const __m128 f1 = plane(w.rows.far_bytes[1], r.org_far[1], r.inv_far[1]);
      const __m128 f2 = plane(w.rows.far_bytes[2], r.org_far[2], r.inv_far[2]);
      __m128 entry = _mm_max_ps(_mm_max_ps(n0, n1), _mm_max_ps(n2, _mm_set1_ps(r.t_min)));
      __m128 exit = _mm_min_ps(_mm_min_ps(f0, f1), _mm_min_ps(f2, _mm_set1_ps(t_max_f)));
      if constexpr (!kNonNegative) {
        const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
        const __m128 slack = _mm_set1_ps(kBoxSlack);
        entry = _mm_sub_ps(entry, _mm_mul_ps(slack, _mm_and_ps(entry, abs_mask)));
        exit = _mm_add_ps(exit, _mm_mul_ps(slack, _mm_and_ps(exit, abs_mask)));
      }
      _mm_store_ps(entry_out + o, entry);
      mask |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(entry, exit))) << o;
    }
    return mask;
  }
#endif
  unsigned mask = 0;
  int near_row[3], far_row[3];
  for (int a = 0; a < 3; ++a) {
    near_row[a] = WideRay::row(w.rows.near_bytes[a]);
    far_row[a] = WideRay::row(w.rows.far_bytes[a]);
  }
  for (int c = 0; c < kBvhWidth; ++c) {
    const float n0 = (node.bounds[near_row[0]][c] - r.org_near[0]) * r.inv_near[0];
    const float n1 = (node.bounds[near_row[1]][c] - r.org_near[1]) * r.inv_near[1];
    const float n2 = (node.bounds[near_row[2]][c] - r.org_near[2]) * r.inv_near[2];
    const float f0 = (node.bounds[far_row[0]][c] - r.org_far[0]) * r.inv_far[0];
    const float f1 = (node.bounds[far_row[1]][c] - r.org_far[1]) * r.inv_far[1];
    const float f2 = (node.bounds[far_row[2]][c] - r.org_far[2]) * r.inv_far[2];
    float entry = maxps(maxps(n0, n1), maxps(n2, r.t_min));
    float exit = minps(minps(f0, f1), minps(f2, t_max_f));
    if constexpr (!kNonNegative) {
      entry -= kBoxSlack * std::abs(entry);
      exit += kBoxSlack * std::abs(exit);
    }
    entry_out[c] = entry;
    mask |= entry <= exit ? (1u << c) : 0u;
  }
  return mask;
#endif
}

// The index of mask's lowest set bit (mask != 0), unsigned: it indexes a node's child
// slots, and an int would be sign-extended between the box test and the child's load.
[[gnu::always_inline]] inline unsigned lowest_bit(unsigned mask) {
  return static_cast<unsigned>(std::countr_zero(mask));
}

// The cache lines of a leaf's data (leaf_data + ref), fetched when it is put on the
// stack: the leaf test reads its corner groups (line 0) and only then the vertices (the
// lines after), otherwise a second trip to L2 after the first (on the 1M seabed a row of
// camera rays touches more nodes and leaves than L1 holds). Likewise a node's child and
// count (line 3), fetched with its bounds (lines 0-2) rather than after the box test.
[[gnu::always_inline]] inline void prefetch_leaf(const double* leaf_data, std::uint32_t ref) {
  const char* p = reinterpret_cast<const char*>(leaf_data + ref);
  for (int line = 0; line < 3; ++line) __builtin_prefetch(p + 64 * line);
}

// Depth-first traversal, nearest child first; leaf(first, count) may lower *t_max, and the
// boxes' bound is rounded from it again after every leaf (without a branch on whether it
// changed: a nearer hit is a coin toss, and a mispredict here stalls the next box test).
// leaf_data: where leaf references point (Bvh::leaf_data_), for prefetching only.
template <bool kNonNegative, bool kSimd, class Leaf>
void traverse_wide(const BvhNode* nodes, const double* leaf_data, const WideRay& w,
                   double* t_max, Leaf& leaf) {
  float t_max_f = t_max_for_boxes(*t_max, kNonNegative);
  StackEntry stack[kStackSize];
  int sp = 0;
  // the node at hand as its byte offset (Node::child), the root first (always inner)
  const char* const root = reinterpret_cast<const char*>(nodes);
  std::uint32_t current = 0;
  for (;;) {
    const BvhNode& node = *reinterpret_cast<const BvhNode*>(root + current);
    // child and count (line 3) with the bounds, not after them
    __builtin_prefetch(reinterpret_cast<const char*>(&node) + 192);
    alignas(32) float entry[kBvhWidth];
    unsigned mask = child_entries<kNonNegative, kSimd>(node, w, t_max_f, entry);
    if (mask != 0) {
      if ((mask & (mask - 1)) == 0) {  // one child: no sorting, no stack
        const unsigned c = lowest_bit(mask);
        if (node.count[c] == 0) {
          current = node.child[c];
          continue;
        }
        // A leaf: tested at once (its entry is within t_max_f: the box test said so).
        leaf(node.child[c], node.count[c]);
        t_max_f = t_max_for_boxes(*t_max, kNonNegative);
      } else if (const unsigned rest = mask & (mask - 1); (rest & (rest - 1)) == 0) {
        // Two children (most of the rest): the farther onto the stack, the nearer straight
        // on (an inner node) or tested at once (a leaf).
        unsigned near = lowest_bit(mask), far = lowest_bit(rest);
        if (entry[far] < entry[near]) std::swap(near, far);
        const StackEntry e{node.child[far], node.count[far], entry[far]};
        if (e.count == 0)
          __builtin_prefetch(root + e.ref);
        else
          prefetch_leaf(leaf_data, e.ref);
        stack[sp++] = e;
        if (node.count[near] == 0) {
          current = node.child[near];
          continue;
        }
        leaf(node.child[near], node.count[near]);
        t_max_f = t_max_for_boxes(*t_max, kNonNegative);
      } else {
        // The hit children onto the stack sorted by entry, nearest on top (insertion
        // sort of <= 8 in place on the stack); their nodes (first line) and leaves
        // prefetched.
        const int base = sp;
        for (; mask != 0; mask &= mask - 1) {
          const unsigned c = lowest_bit(mask);
          const StackEntry e{node.child[c], node.count[c], entry[c]};
          if (e.count == 0)
            __builtin_prefetch(root + e.ref);
          else
            prefetch_leaf(leaf_data, e.ref);
          int k = sp++;
          while (k > base && stack[k - 1].t < e.t) {
            stack[k] = stack[k - 1];
            --k;
          }
          stack[k] = e;
        }
        // The nearest straight on when it is an inner node (leaves are tested below, in
        // the same loop as popped ones).
        if (stack[sp - 1].count == 0) {
          current = stack[--sp].ref;
          continue;
        }
      }
    }
    for (;;) {  // pop the next box still within reach; test leaves on the way
      if (sp == 0) return;
      const StackEntry& e = stack[--sp];
      if (!(e.t <= t_max_f)) continue;
      if (e.count == 0) {
        current = e.ref;
        break;
      }
      leaf(e.ref, e.count);
      t_max_f = t_max_for_boxes(*t_max, kNonNegative);
    }
  }
}

// The nearest hit among a leaf's count triangles, into *best. With AVX2, four triangles
// at once (gathered from the leaf's vertices; with AVX-512 picked out of rows of them by
// permutes): detail::intersect's very operations in the same order (-ffp-contract=off: no
// FMA), so the same bits; a triangle with a zero edge function goes to intersect() itself
// (its exact fallback), those with mixed signs are rejected as intersect() rejects them,
// the rest finish here (det, t, u, v as there).
[[gnu::always_inline]] inline void leaf_nearest(const detail::PreparedRay& r,
                                                const LeafView& leaf, std::uint32_t count,
                                                const std::uint32_t* ids, Nearest* best) {
#if defined(AIMPATH_BVH_AVX2)
  const double* v = leaf.vertices;
  const __m256d ox = _mm256_set1_pd(r.org[r.kx]), oy = _mm256_set1_pd(r.org[r.ky]),
                oz = _mm256_set1_pd(r.org[r.kz]);
  const __m256d sx = _mm256_set1_pd(r.sx), sy = _mm256_set1_pd(r.sy);
  const __m256d zero = _mm256_setzero_pd();
  for (std::uint32_t k0 = 0; k0 < count; k0 += 4) {
    const std::uint32_t n = std::min<std::uint32_t>(4, count - k0);
    // The group's corner offsets, as stored (lanes past the leaf are 0: vertex 0).
    const unsigned char* group = leaf.idx + kLeafGroupBytes * (k0 / 4);
#if defined(AIMPATH_BVH_AVX512)
    // Corner j of the four triangles: each vertex loaded as a row of four doubles (x, y, z
    // and whatever follows it; Bvh pads the leaf data by a word), two rows to a 512-bit
    // register, and an axis picked out of the four rows by one two-source permute (lane l:
    // element `axis` of row l). The same values as 36 scalar loads and their inserts, or 9
    // gathers (slow on Zen 4), in 12 loads and 9 permutes.
    auto o = [&](int j, int l) {
      std::uint16_t offset;
      std::memcpy(&offset, group + 8 * j + 2 * l, 2);
      return offset;
    };
    // (The insert and extract with a zero source under an all-ones mask: the plain ones
    // merge into an undefined vector, which GCC 12 warns about; the same instructions.)
    auto rows = [&](int j, int l) {  // the rows of corner j of triangles l and l + 1
      return _mm512_mask_insertf64x4(_mm512_setzero_pd(), 0xff,
                                     _mm512_castpd256_pd512(_mm256_loadu_pd(v + o(j, l))),
                                     _mm256_loadu_pd(v + o(j, l + 1)), 1);
    };
    const __m512d rows01[3] = {rows(0, 0), rows(1, 0), rows(2, 0)};
    const __m512d rows23[3] = {rows(0, 2), rows(1, 2), rows(2, 2)};
    auto g = [&](int j, int axis) {
      const __m512i lanes = _mm512_add_epi64(_mm512_set1_epi64(axis),
                                             _mm512_set_epi64(0, 0, 0, 0, 12, 8, 4, 0));
      return _mm512_mask_extractf64x4_pd(_mm256_setzero_pd(), 0xf,
                                         _mm512_permutex2var_pd(rows01[j], lanes, rows23[j]), 0);
    };
    constexpr int v0 = 0, v1 = 1, v2 = 2;
#else
    auto offsets = [&](int j) {
      return _mm_cvtepu16_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(group + 8 * j)));
    };
    // The masked gather with a zero source (the plain one starts from an undefined
    // vector, which GCC 12 warns about).
    const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    auto g = [&](__m128i vi, int axis) {
      return _mm256_mask_i32gather_pd(_mm256_setzero_pd(), v + axis, vi, all, 8);
    };
    const __m128i v0 = offsets(0), v1 = offsets(1), v2 = offsets(2);
#endif
    const __m256d a_kz = _mm256_sub_pd(g(v0, r.kz), oz);
    const __m256d b_kz = _mm256_sub_pd(g(v1, r.kz), oz);
    const __m256d c_kz = _mm256_sub_pd(g(v2, r.kz), oz);
    const __m256d ax = _mm256_sub_pd(_mm256_sub_pd(g(v0, r.kx), ox), _mm256_mul_pd(sx, a_kz));
    const __m256d ay = _mm256_sub_pd(_mm256_sub_pd(g(v0, r.ky), oy), _mm256_mul_pd(sy, a_kz));
    const __m256d bx = _mm256_sub_pd(_mm256_sub_pd(g(v1, r.kx), ox), _mm256_mul_pd(sx, b_kz));
    const __m256d by = _mm256_sub_pd(_mm256_sub_pd(g(v1, r.ky), oy), _mm256_mul_pd(sy, b_kz));
    const __m256d cx = _mm256_sub_pd(_mm256_sub_pd(g(v2, r.kx), ox), _mm256_mul_pd(sx, c_kz));
    const __m256d cy = _mm256_sub_pd(_mm256_sub_pd(g(v2, r.ky), oy), _mm256_mul_pd(sy, c_kz));
    const __m256d u = _mm256_sub_pd(_mm256_mul_pd(cx, by), _mm256_mul_pd(cy, bx));
    const __m256d vv = _mm256_sub_pd(_mm256_mul_pd(ax, cy), _mm256_mul_pd(ay, cx));
    const __m256d w = _mm256_sub_pd(_mm256_mul_pd(bx, ay), _mm256_mul_pd(by, ax));
    const __m256d neg = _mm256_or_pd(
        _mm256_or_pd(_mm256_cmp_pd(u, zero, _CMP_LT_OQ), _mm256_cmp_pd(vv, zero, _CMP_LT_OQ)),
        _mm256_cmp_pd(w, zero, _CMP_LT_OQ));
    const __m256d pos = _mm256_or_pd(
        _mm256_or_pd(_mm256_cmp_pd(u, zero, _CMP_GT_OQ), _mm256_cmp_pd(vv, zero, _CMP_GT_OQ)),
        _mm256_cmp_pd(w, zero, _CMP_GT_OQ));
    const __m256d any_zero = _mm256_or_pd(
        _mm256_or_pd(_mm256_cmp_pd(u, zero, _CMP_EQ_OQ), _mm256_cmp_pd(vv, zero, _CMP_EQ_OQ)),
        _mm256_cmp_pd(w, zero, _CMP_EQ_OQ));
    const unsigned mixed = static_cast<unsigned>(_mm256_movemask_pd(_mm256_and_pd(neg, pos)));
    const unsigned zeros = static_cast<unsigned>(_mm256_movemask_pd(any_zero));
    const unsigned lanes = (1u << n) - 1u;
    // A zero edge function: intersect() itself (its exact fallback). None: the rest of
    // intersect() here, lane by lane the same operations.
    for (unsigned m = zeros & lanes; m != 0; m &= m - 1)
      test_triangle(r, leaf, k0 + static_cast<std::uint32_t>(std::countr_zero(m)), ids, best);
    unsigned same_sign = ~mixed & ~zeros & lanes;
    if (same_sign == 0) continue;
    const __m256d sz = _mm256_set1_pd(r.sz);
    const __m256d det = _mm256_add_pd(_mm256_add_pd(u, vv), w);
    const __m256d t_num = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(u, _mm256_mul_pd(sz, a_kz)),
                      _mm256_mul_pd(vv, _mm256_mul_pd(sz, b_kz))),
        _mm256_mul_pd(w, _mm256_mul_pd(sz, c_kz)));
    same_sign &= ~static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(det, zero, _CMP_EQ_OQ)));
    if (same_sign == 0) continue;
    // t for all lanes; u and v (v / det, w / det: the same correctly rounded divisions
    // as intersect()'s) only for the lane that becomes the nearest.
    alignas(32) double t[4], num_u[4], num_v[4], den[4];
    _mm256_store_pd(t, _mm256_div_pd(t_num, det));
    int nearest = -1;
    for (; same_sign != 0; same_sign &= same_sign - 1) {
      const int j = std::countr_zero(same_sign);
      if (!(t[j] >= r.t_min && t[j] <= best->t)) continue;
      const std::uint32_t id = ids[leaf.first_slot + k0 + static_cast<std::uint32_t>(j)];
      if (detail::nearer(t[j], id, best->t, best->id)) {
        best->t = t[j];
        best->id = id;
        nearest = j;
      }
    }
    if (nearest >= 0) {
      _mm256_store_pd(num_u, vv);
      _mm256_store_pd(num_v, w);
      _mm256_store_pd(den, det);
      best->hit = detail::Candidate{t[nearest], num_u[nearest] / den[nearest],
                                    num_v[nearest] / den[nearest]};
    }
  }
#else
  for (std::uint32_t k = 0; k < count; ++k) test_triangle(r, leaf, k, ids, best);
#endif
}

// The nearest hit in the tree, into *best (its t bounds the search).
template <bool kNonNegative, bool kSimd>
void nearest_hit(const BvhNode* nodes, const WideRay& w, const double* data,
                 const std::uint32_t* ids, const detail::PreparedRay& r, Nearest* best) {
  auto leaf = [&](std::uint32_t ref, std::uint32_t count) {
    leaf_nearest(r, LeafView(data, ref, count), count, ids, best);
  };
  traverse_wide<kNonNegative, kSimd>(nodes, data, w, &best->t, leaf);
}
