// The ray's data for the BVH's float box test (bvh_traverse.cpp, bvh_traverse.inc): the origin
// moved past itself, the inverse direction with its slack. Private to src/raycast
// (tested against its reference in box_ray_test.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "float_round.hpp"
#include "watertight.hpp"

namespace aimpath::raycast::detail {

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
//   dropped by the min/max order (with at most its partner in the tree of
//   child_entries), which leaves that axis (those axes) unbounded.
// Direction components below 2^-127 of the largest (inverse beyond float) are clamped.
constexpr float kBoxSlack = 0x1p-20f;

struct BoxRay {
  // lanes 0..2: axes x, y, z; lane 3: padding (what make_box_ray's SSE stores leave)
  alignas(16) float org_near[4];
  alignas(16) float org_far[4];
  alignas(16) float inv_near[4];
  alignas(16) float inv_far[4];
  float t_min;
  unsigned signs = 0;  // bit a set: direction[a] negative (sign bit, so -0 counts)
};

// Fills *out in place (field by field: a copy of the struct right after its scalar
// stores would stall on store forwarding). Axis by axis in plain C++: the reference of
// make_box_ray below (and it, where there is no SSE2).
[[gnu::always_inline]] inline void make_box_ray_reference(const PreparedRay& r, BoxRay* out) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr float kFloatMax = std::numeric_limits<float>::max();
  const bool non_negative = r.t_min >= 0.0;
  BoxRay& b = *out;
  b.signs = 0;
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
    const float up = step_up_past(r.org[a]);  // next_up(round_up(org)), branch-free
    const float down = step_down_past(r.org[a]);
    b.org_near[a] = negative ? down : up;
    b.org_far[a] = negative ? up : down;
    b.signs |= negative ? (1u << a) : 0u;
  }
  for (float* lane3 : {&b.org_near[3], &b.org_far[3], &b.inv_near[3], &b.inv_far[3]})
    *lane3 = 0.0f;
  b.t_min = round_down(r.t_min);
}

// make_box_ray_reference's result, bit for bit, the three axes in SSE2 lanes (the ray's
// set-up is a sixth of a camera ray's time): the conversions round to nearest as the
// casts do, x · 1 is x, and the origin's steps are step_up_past / step_down_past on
// integer lanes.
[[gnu::always_inline]] inline void make_box_ray(const PreparedRay& r, BoxRay* out) {
#if defined(__SSE2__)
  constexpr float kFloatMax = std::numeric_limits<float>::max();
  BoxRay& b = *out;
  const __m128d sign_d = _mm_set1_pd(-0.0);
  const __m128d d01 = _mm_loadu_pd(r.dir), d2 = _mm_set_sd(r.dir[2]);
  const __m128d o01 = _mm_loadu_pd(r.org), o2 = _mm_set_sd(r.org[2]);
  // Lanes 0..3 of a float vector from two double pairs (lane 3 from d2's upper lane: 0).
  auto pack = [](__m128d lo, __m128d hi) {
    return _mm_movelh_ps(_mm_cvtpd_ps(lo), _mm_cvtpd_ps(hi));
  };
  // A 64-bit lane mask pair as 32-bit lanes.
  auto pack_mask = [](__m128d lo, __m128d hi) {
    return _mm_castps_si128(
        _mm_shuffle_ps(_mm_castpd_ps(lo), _mm_castpd_ps(hi), _MM_SHUFFLE(2, 0, 2, 0)));
  };
  // 1 / |d|, clamped to the float range where d != 0, +inf where d == 0.
  const __m128d one = _mm_set1_pd(1.0), fmax = _mm_set1_pd(static_cast<double>(kFloatMax));
  const __m128d zero_d = _mm_setzero_pd();
  const __m128d a01 = _mm_andnot_pd(sign_d, d01), a2 = _mm_andnot_pd(sign_d, d2);
  // (a2's upper lane is 0: its quotient is inf, in the padding lane only)
  const __m128 inv_clamped =
      pack(_mm_min_pd(_mm_div_pd(one, a01), fmax), _mm_min_pd(_mm_div_pd(one, a2), fmax));
  const __m128i is_zero = pack_mask(_mm_cmpeq_pd(d01, zero_d), _mm_cmpeq_pd(d2, zero_d));
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 zero_lanes = _mm_castsi128_ps(is_zero);
  const __m128 inv = _mm_or_ps(_mm_and_ps(zero_lanes, inf), _mm_andnot_ps(zero_lanes, inv_clamped));
  const bool non_negative = r.t_min >= 0.0;
  const __m128 inv_near = _mm_mul_ps(inv, _mm_set1_ps(non_negative ? 1.0f - kBoxSlack : 1.0f));
  const __m128 inv_far = _mm_mul_ps(inv, _mm_set1_ps(non_negative ? 1.0f + kBoxSlack : 1.0f));
  // The sign bits of d (as float sign bits; -0 counts) and the negative lanes as a mask.
  const __m128 sign = _mm_and_ps(pack(d01, d2), _mm_set1_ps(-0.0f));
  const __m128i negative = _mm_srai_epi32(_mm_castps_si128(sign), 31);
  // The origin's steps: key of the nearest float, +-1, +-1 more where it is on the wrong side.
  const __m128 f = pack(o01, o2);
  const __m128i bits = _mm_castps_si128(f);
  const __m128i s = _mm_srai_epi32(bits, 31);
  const __m128i magnitude = _mm_and_si128(bits, _mm_set1_epi32(0x7fffffff));
  const __m128i key = _mm_sub_epi32(_mm_xor_si128(magnitude, s), s);
  const __m128d f01 = _mm_cvtps_pd(f), f2 = _mm_cvtps_pd(_mm_movehl_ps(f, f));
  const __m128i below = pack_mask(_mm_cmplt_pd(f01, o01), _mm_cmplt_pd(f2, o2));  // -1: f < o
  const __m128i above = pack_mask(_mm_cmpgt_pd(f01, o01), _mm_cmpgt_pd(f2, o2));  // -1: f > o
  const __m128i ones = _mm_set1_epi32(1);
  const __m128i k_up = _mm_sub_epi32(_mm_add_epi32(key, ones), below);
  const __m128i k_down = _mm_add_epi32(_mm_sub_epi32(key, ones), above);
  const __m128i sign_bit = _mm_set1_epi32(static_cast<int>(0x80000000u));
  const __m128i zero_i = _mm_setzero_si128();
  auto select = [](__m128i m, __m128i x, __m128i y) {  // m ? x : y
    return _mm_or_si128(_mm_and_si128(m, x), _mm_andnot_si128(m, y));
  };
  // key k back to bits: k > 0 (up) / k >= 0 (down): k; else 0x80000000 | -k
  const __m128i up = select(_mm_cmpgt_epi32(k_up, zero_i), k_up,
                            _mm_or_si128(sign_bit, _mm_sub_epi32(zero_i, k_up)));
  const __m128i down = select(_mm_cmpgt_epi32(k_down, _mm_set1_epi32(-1)), k_down,
                              _mm_or_si128(sign_bit, _mm_sub_epi32(zero_i, k_down)));
  _mm_store_ps(b.inv_near, _mm_xor_ps(inv_near, sign));
  _mm_store_ps(b.inv_far, _mm_xor_ps(inv_far, sign));
  _mm_store_ps(b.org_near, _mm_castsi128_ps(select(negative, down, up)));
  _mm_store_ps(b.org_far, _mm_castsi128_ps(select(negative, up, down)));
  // lane 3 (padding) as the reference leaves it: 0
  for (float* lane3 : {&b.org_near[3], &b.org_far[3], &b.inv_near[3], &b.inv_far[3]})
    *lane3 = 0.0f;
  b.signs = static_cast<unsigned>(_mm_movemask_ps(sign)) & 7u;
  b.t_min = round_down(r.t_min);
#else
  make_box_ray_reference(r, out);
#endif
}

// The box test's bound for a ray's t_max (never NaN; >= 0 when non_negative): rounded up,
// and for a line (t_min < 0) widened by the slack as the entries are.
inline float t_max_for_boxes(double t_max, bool non_negative) {
  if (non_negative) return round_up_non_negative(t_max);
  const float t = round_up(t_max);
  return t + kBoxSlack * std::abs(t);
}

}  // namespace aimpath::raycast::detail
