// Watertight ray–triangle test (Woop, Benthin, Wald 2013, "Watertight Ray/Triangle
// Intersection", JCGT 2(1)), in double, shared by the BVH and the brute-force reference
// so both make bit-identical decisions. Private to src/raycast.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "aimpath/raycast/ray.hpp"

namespace aimpath::raycast::detail {

/// A ray made ready for the test: the direction scaled by a power of two so that its
/// largest component is in [0.5, 1) (exact, and no overflow in the shear constants),
/// t_min/t_max in the scaled units, and the shear of WBW §3 (kz = dominant axis).
/// Filled only by prepare_ray (no default values: nine stores a ray that it overwrites).
struct PreparedRay {
  double org[3];
  double dir[3];
  int t_exponent;  // t_ray = ldexp(t_scaled, -t_exponent)
  double t_min;
  double t_max;
  int kx, ky, kz;
  double sx, sy, sz;
};

/// Coordinates beyond this are outside what the float boxes of the BVH can bound; such
/// triangles are skipped and such rays never hit, in the BVH and the reference alike.
inline constexpr double kMaxCoordinate = 1e30;

/// The largest |direction component| of a ray that can hit something; 0 when its
/// direction is zero or not finite or its origin not finite or beyond kMaxCoordinate.
inline double largest_direction_component(const Ray& ray) {
  double max_abs = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = ray.direction[a];
    const double o = ray.origin[a];
    if (!std::isfinite(d) || !std::isfinite(o) || std::abs(o) > kMaxCoordinate) return 0.0;
    max_abs = std::max(max_abs, std::abs(d));
  }
  return max_abs;
}

/// The shear of WBW §3 from out->dir: kz the dominant axis, kx and ky the others in the
/// order that keeps the edge functions' winding, and the constants sx, sy, sz.
inline void set_shear(PreparedRay* out) {
  int kz = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(out->dir[a]) > std::abs(out->dir[kz])) kz = a;
  int kx = (kz + 1) % 3;
  int ky = (kx + 1) % 3;
  if (out->dir[kz] < 0.0) std::swap(kx, ky);  // keeps the winding of the edge functions
  out->kx = kx;
  out->ky = ky;
  out->kz = kz;
  out->sx = out->dir[kx] / out->dir[kz];
  out->sy = out->dir[ky] / out->dir[kz];
  out->sz = 1.0 / out->dir[kz];
}

/// prepare_ray as first written, with frexp and ldexp: the reference the fast one below
/// is tested against, and its fallback for extreme directions.
inline bool prepare_ray_reference(const Ray& ray, PreparedRay* out) {
  const double max_abs = largest_direction_component(ray);
  if (!(max_abs > 0.0)) return false;
  if (!(ray.t_min <= ray.t_max)) return false;  // also rejects NaN
  int e = 0;
  std::frexp(max_abs, &e);  // max_abs = f * 2^e, f in [0.5, 1)
  for (int a = 0; a < 3; ++a) {
    out->org[a] = ray.origin[a];
    out->dir[a] = std::ldexp(ray.direction[a], -e);
  }
  out->t_exponent = e;
  out->t_min = std::ldexp(ray.t_min, e);
  out->t_max = std::ldexp(ray.t_max, e);
  set_shear(out);
  return true;
}

/// 2^k, exactly, for k in [-1074, 1023] (subnormal below -1022).
inline double pow2(int k) {
  if (k >= -1022) return std::bit_cast<double>(static_cast<std::uint64_t>(k + 1023) << 52);
  return std::bit_cast<double>(std::uint64_t{1} << (k + 1074));
}

/// Fills *out; false when the ray can hit nothing (non-finite or zero direction,
/// non-finite origin, empty or NaN t range). The same result, bit for bit, as
/// prepare_ray_reference, without its libm calls when the largest direction component is
/// a normal double below 2^1023: frexp is then the exponent field, and ldexp by e is a
/// multiplication by 2^e, which (like ldexp) is exact or, for a subnormal or overflowing
/// result, correctly rounded. Else the reference. With SSE2 the checks of
/// largest_direction_component are compares of the six coordinates at once, not six
/// branches (a ray's set-up is about a seventh of a camera ray's time; the checks were 43
/// of its ~340 instructions).
[[gnu::always_inline]] inline bool prepare_ray(const Ray& ray, PreparedRay* out) {
#if defined(__SSE2__)
  const __m128d d01 = _mm_loadu_pd(ray.direction.data()), d2 = _mm_load_sd(&ray.direction[2]);
  const __m128d o01 = _mm_loadu_pd(ray.origin.data()), o2 = _mm_load_sd(&ray.origin[2]);
  const __m128d sign = _mm_set1_pd(-0.0);
  const __m128d a01 = _mm_andnot_pd(sign, d01), a2 = _mm_andnot_pd(sign, d2);
  // |d| <= DBL_MAX (finite) and |o| <= kMaxCoordinate; NaN compares false (upper lanes of
  // d2, o2 are 0 and pass)
  const __m128d dmax = _mm_set1_pd(std::numeric_limits<double>::max());
  const __m128d omax = _mm_set1_pd(kMaxCoordinate);
  const __m128d ok = _mm_and_pd(
      _mm_and_pd(_mm_cmple_pd(a01, dmax), _mm_cmple_pd(a2, dmax)),
      _mm_and_pd(_mm_cmple_pd(_mm_andnot_pd(sign, o01), omax),
                 _mm_cmple_pd(_mm_andnot_pd(sign, o2), omax)));
  if (_mm_movemask_pd(ok) != 3) return false;
  const double max_abs =
      _mm_cvtsd_f64(_mm_max_sd(_mm_max_sd(a01, _mm_unpackhi_pd(a01, a01)), a2));
#else
  const double max_abs = largest_direction_component(ray);
#endif
  if (!(max_abs > 0.0)) return false;
  if (!(ray.t_min <= ray.t_max)) return false;
  const int field = static_cast<int>(std::bit_cast<std::uint64_t>(max_abs) >> 52) & 0x7ff;
  const int e = field - 1022;  // max_abs = f * 2^e, f in [0.5, 1)
  if (field == 0 || e > 1023) return prepare_ray_reference(ray, out);
  const double down = pow2(-e), up = pow2(e);
#if defined(__SSE2__)
  _mm_storeu_pd(out->org, o01);
  _mm_store_sd(&out->org[2], o2);
  const __m128d scale = _mm_set1_pd(down);
  _mm_storeu_pd(out->dir, _mm_mul_pd(d01, scale));
  _mm_store_sd(&out->dir[2], _mm_mul_sd(d2, scale));
#else
  for (int a = 0; a < 3; ++a) {
    out->org[a] = ray.origin[a];
    out->dir[a] = ray.direction[a] * down;
  }
#endif
  out->t_exponent = e;
  out->t_min = ray.t_min * up;
  out->t_max = ray.t_max * up;
  set_shear(out);
  return true;
}

/// True when the triangle can be hit: finite, inside kMaxCoordinate, non-zero area.
inline bool triangle_usable(const double* p0, const double* p1, const double* p2) {
  for (int a = 0; a < 3; ++a) {
    for (const double* p : {p0, p1, p2})
      if (!(std::abs(p[a]) <= kMaxCoordinate)) return false;  // NaN fails too
  }
  const double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
  const double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
  const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]};
  return n[0] != 0.0 || n[1] != 0.0 || n[2] != 0.0;
}

/// a·b − c·d with the sign exact (error-free products, then one rounded sum): the
/// "higher precision" fallback of WBW for an edge function that rounds to zero.
inline double exact_sign_difference(double a, double b, double c, double d) {
  const double p = a * b;
  const double q = c * d;
  const double ep = std::fma(a, b, -p);
  const double eq = std::fma(c, d, -q);
  return (p - q) + (ep - eq);
}

/// A hit in the scaled units of a PreparedRay: t, and the barycentric weights of V1, V2.
struct Candidate {
  double t;
  double u;
  double v;
};

/// The watertight test (paper Eq. 6–12 solved as in WBW): a ray through a shared edge or
/// vertex hits every adjacent triangle (the edge functions of a shared edge are exact
/// negations), never none. Both faces are hit. t must be in [ray.t_min, t_max].
[[gnu::always_inline]] inline bool intersect(const PreparedRay& r, const double* p0, const double* p1,
                      const double* p2, double t_max, Candidate* out) {
  const int kx = r.kx, ky = r.ky, kz = r.kz;
  const double a_kz = p0[kz] - r.org[kz];
  const double b_kz = p1[kz] - r.org[kz];
  const double c_kz = p2[kz] - r.org[kz];
  const double ax = (p0[kx] - r.org[kx]) - r.sx * a_kz;
  const double ay = (p0[ky] - r.org[ky]) - r.sy * a_kz;
  const double bx = (p1[kx] - r.org[kx]) - r.sx * b_kz;
  const double by = (p1[ky] - r.org[ky]) - r.sy * b_kz;
  const double cx = (p2[kx] - r.org[kx]) - r.sx * c_kz;
  const double cy = (p2[ky] - r.org[ky]) - r.sy * c_kz;

  double u = cx * by - cy * bx;
  double v = ax * cy - ay * cx;
  double w = bx * ay - by * ax;
  if (u == 0.0) u = exact_sign_difference(cx, by, cy, bx);
  if (v == 0.0) v = exact_sign_difference(ax, cy, ay, cx);
  if (w == 0.0) w = exact_sign_difference(bx, ay, by, ax);
  if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return false;
  const double det = u + v + w;
  if (det == 0.0) return false;  // seen edge-on
  const double t = (u * (r.sz * a_kz) + v * (r.sz * b_kz) + w * (r.sz * c_kz)) / det;
  if (!(t >= r.t_min && t <= t_max)) return false;
  out->t = t;
  out->u = v / det;
  out->v = w / det;
  return true;
}

/// True when (t, id) is nearer than (best_t, best_id): the lowest index wins a tie, so
/// the nearest hit does not depend on the order triangles are tried in.
inline bool nearer(double t, std::uint32_t id, double best_t, std::uint32_t best_id) {
  return t < best_t || (t == best_t && id < best_id);
}

/// The public Hit for a candidate of triangle id on the original ray. ldexp(t,
/// -t_exponent) is a multiplication where 2^-t_exponent is a double (the same rounding);
/// ldexp itself otherwise (a subnormal direction).
inline Hit make_hit(const Ray& ray, const PreparedRay& r, const Candidate& c, std::uint32_t id) {
  Hit hit;
  const int k = -r.t_exponent;
  hit.t = k >= -1074 && k <= 1023 ? c.t * pow2(k) : std::ldexp(c.t, k);
  hit.triangle = id;
  hit.u = c.u;
  hit.v = c.v;
  hit.point = ray.origin + hit.t * ray.direction;
  return hit;
}

}  // namespace aimpath::raycast::detail
