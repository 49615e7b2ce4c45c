// Private: exact orientation and in-circle signs by Shewchuk's floating-point expansion
// arithmetic ("Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric
// Predicates", 1997; the algorithms of his public-domain predicates.c: Two_Sum,
// Two_Product, fast_expansion_sum_zeroelim, scale_expansion_zeroelim), for the inputs
// the static float filter of delaunay2d.cpp cannot decide.
//
// Three stages after that filter (stage A), each exact:
//  - integer: when every coordinate difference is exact (all Two_Diff tails zero) and
//    the differences are integers m·2^-s, |m| < 2^61, for one s, the determinant in
//    __int128 / 256-bit integers. On grids (differences of nearby coordinates are exact,
//    Sterbenz, and on one scale) this decides nearly everything, and cheaply.
//  - stage B (Shewchuk's): the determinant of the rounded differences as an exact
//    expansion. Its sign is the answer when its estimate clears Shewchuk's stage-B
//    error bound, or when the differences were exact (then it is the exact determinant).
//  - exact: otherwise the determinant of the exact differences (each a 2-component
//    expansion: rounded value and tail), multiplied out in full. Slow (up to 1536
//    components for in-circle) but rare.
// Stage B alone costs about as much as CGAL's exact fallback on a grid's in-circle tests
// (a 96-component expansion); the integer stage in front of it is what makes the exact
// path cheap there (figures: docs/performance.md, Meshing). Shewchuk's stage C (a
// first-order correction with the tails) is left out: it only pays where the tails are
// nonzero, which the grids and the jittered clouds almost never reach.
//
// Range: expansion arithmetic is exact only without overflow and with every product
// error representable (and the integer stage's scaling needs normal exponents).
// in_range() accepts coordinates that are 0 or of magnitude in [2^-200, 2^200]
// (conservative): every such coordinate is an integer multiple of 2^-252, so every
// difference is 0 or in [2^-252, 2^201], and every exact intermediate of the degree-4
// in-circle polynomial (expansion components, product errors) is 0 or a multiple of
// 2^-1008 (no underflow: the smallest normal is 2^-1022), and below ~2^820 (no
// overflow). Outside it (and for inf / NaN) the callers use CGAL's exact predicates.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace aimpath::surface::detail::expansion {

constexpr double kEpsilon = 0x1p-53;
// Shewchuk's stage-B bounds: the rounded differences' determinant, computed exactly,
// has the sign of the true one when |estimate| ≥ bound × permanent.
constexpr double kOrientBoundB = (2.0 + 12.0 * kEpsilon) * kEpsilon;
constexpr double kInCircleBoundB = (4.0 + 48.0 * kEpsilon) * kEpsilon;
constexpr double kMinMagnitude = 0x1p-200;
constexpr double kMaxMagnitude = 0x1p200;

/// Whether x is 0 or of magnitude in [2^-200, 2^200] (false for inf and NaN).
inline bool in_range(double x) {
  const double a = std::abs(x);
  return a == 0.0 || (a >= kMinMagnitude && a <= kMaxMagnitude);
}

// x + y = a + b exactly, x = fl(a + b).
inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double b_virtual = x - a;
  const double a_virtual = x - b_virtual;
  y = (a - a_virtual) + (b - b_virtual);
}

// x + y = a + b exactly, when |a| ≥ |b| (or a = 0).
inline void fast_two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  y = b - (x - a);
}

// x + y = a − b exactly.
inline void two_diff(double a, double b, double& x, double& y) {
  x = a - b;
  const double b_virtual = a - x;
  const double a_virtual = x + b_virtual;
  y = (a - a_virtual) + (b_virtual - b);
}

// x + y = a · b exactly (no underflow), x = fl(a · b). With a hardware fused multiply-add
// (__FMA__: -march=native or -mfma) its error is one fma; without, std::fma is a libm
// call (the stages would then cost more than CGAL's), so Dekker's product of
// Veltkamp halves (a = hi + lo, 26 bits each) is used, as in Shewchuk's predicates.c.
#ifdef __FMA__
struct Split {
  explicit Split(double) {}
};
inline void two_product(double a, double b, double& x, double& y) {
  x = a * b;
  y = std::fma(a, b, -x);
}
inline void two_product(double a, double b, const Split&, double& x, double& y) { two_product(a, b, x, y); }
#else
struct Split {
  explicit Split(double a) {
    constexpr double kSplitter = 134217729.0;  // 2^27 + 1
    const double c = kSplitter * a;
    const double big = c - a;
    hi = c - big;
    lo = a - hi;
  }
  double hi, lo;
};
// b already split.
inline void two_product(double a, double b, const Split& bs, double& x, double& y) {
  x = a * b;
  const Split as(a);
  const double err1 = x - as.hi * bs.hi;
  const double err2 = err1 - as.lo * bs.hi;
  const double err3 = err2 - as.hi * bs.lo;
  y = as.lo * bs.lo - err3;
}
inline void two_product(double a, double b, double& x, double& y) { two_product(a, b, Split(b), x, y); }
#endif

// (x3, x2, x1, x0) = (a1 + a0) − (b1 + b0), a 4-component expansion (zeros kept).
inline void two_two_diff(double a1, double a0, double b1, double b0, double* x) {
  double i, j, k;
  two_diff(a0, b0, i, x[0]);
  two_sum(a1, i, j, k);
  two_diff(k, b1, i, x[1]);
  two_sum(j, i, x[3], x[2]);
}

/// h = e + f (expansions, least significant component first; e and f nonoverlapping),
/// zero components removed; returns h's length (≥ 1). h must hold elen + flen and not
/// alias e or f.
inline std::size_t sum(std::size_t elen, const double* e, std::size_t flen, const double* f, double* h) {
  std::size_t ei = 0, fi = 0, hi = 0;
  double e_now = e[0], f_now = f[0];
  double q;
  auto next_e = [&] { e_now = ++ei < elen ? e[ei] : 0.0; };
  auto next_f = [&] { f_now = ++fi < flen ? f[fi] : 0.0; };
  if ((f_now > e_now) == (f_now > -e_now)) {
    q = e_now;
    next_e();
  } else {
    q = f_now;
    next_f();
  }
  double q_new, hh;
  if (ei < elen && fi < flen) {
    if ((f_now > e_now) == (f_now > -e_now)) {
      fast_two_sum(e_now, q, q_new, hh);
      next_e();
    } else {
      fast_two_sum(f_now, q, q_new, hh);
      next_f();
    }
    q = q_new;
    if (hh != 0.0) h[hi++] = hh;
    while (ei < elen && fi < flen) {
      if ((f_now > e_now) == (f_now > -e_now)) {
        two_sum(q, e_now, q_new, hh);
        next_e();
      } else {
        two_sum(q, f_now, q_new, hh);
        next_f();
      }
      q = q_new;
      if (hh != 0.0) h[hi++] = hh;
    }
  }
  while (ei < elen) {
    two_sum(q, e_now, q_new, hh);
    next_e();
    q = q_new;
    if (hh != 0.0) h[hi++] = hh;
  }
  while (fi < flen) {
    two_sum(q, f_now, q_new, hh);
    next_f();
    q = q_new;
    if (hh != 0.0) h[hi++] = hh;
  }
  if (q != 0.0 || hi == 0) h[hi++] = q;
  return hi;
}

/// h = b · e, zero components removed; returns h's length (≥ 1). h must hold 2 · elen
/// and not alias e.
inline std::size_t scale(std::size_t elen, const double* e, double b, double* h) {
  std::size_t hi = 0;
  double q, hh;
  const Split bs(b);
  two_product(e[0], b, bs, q, hh);
  if (hh != 0.0) h[hi++] = hh;
  for (std::size_t i = 1; i < elen; ++i) {
    double p1, p0, s;
    two_product(e[i], b, bs, p1, p0);
    two_sum(q, p0, s, hh);
    if (hh != 0.0) h[hi++] = hh;
    fast_two_sum(p1, s, q, hh);
    if (hh != 0.0) h[hi++] = hh;
  }
  if (q != 0.0 || hi == 0) h[hi++] = q;
  return hi;
}

/// h = e · f (the sum of e scaled by each component of f); returns h's length. elen ≤ 16;
/// h and scratch must each hold 2 · elen · flen; neither may alias e or f.
inline std::size_t product(std::size_t elen, const double* e, std::size_t flen, const double* f, double* h,
                           double* scratch) {
  // Accumulate alternately in h and scratch.
  double term[32];
  double* acc = h;
  double* other = scratch;
  std::size_t len = scale(elen, e, f[0], acc);
  for (std::size_t j = 1; j < flen; ++j) {
    const std::size_t tlen = scale(elen, e, f[j], term);
    len = sum(len, acc, tlen, term, other);
    double* swap = acc;
    acc = other;
    other = swap;
  }
  if (acc != h) {
    for (std::size_t i = 0; i < len; ++i) h[i] = acc[i];
  }
  return len;
}

inline void negate(std::size_t len, double* e) {
  for (std::size_t i = 0; i < len; ++i) e[i] = -e[i];
}

/// The sign of an expansion (nonoverlapping: its most significant nonzero component's).
inline int sign(std::size_t len, const double* e) {
  for (std::size_t i = len; i-- > 0;) {
    if (e[i] > 0.0) return 1;
    if (e[i] < 0.0) return -1;
  }
  return 0;
}

inline double estimate(std::size_t len, const double* e) {
  double s = e[0];
  for (std::size_t i = 1; i < len; ++i) s += e[i];
  return s;
}

/// Which stage decided.
enum class Stage { kInteger, kB, kExact };

// ---- The integer stage: exact differences that share one scale --------------------------
//
// When every coordinate difference is exact (all Two_Diff tails zero) and the differences
// are integers m·2^-s with |m| < 2^61 for one s (their magnitudes within ~60 bits of their
// finest bit: grids, and nearby points of any cloud), the determinant is an integer
// polynomial in the m: 2×2 minors and lifts below 2^123 in __int128, their products below
// 2^246 in 256 bits. Its sign is the determinant's. Much cheaper than the expansions.

/// The m = d·2^s of the differences d[0..n), all |m| < 2^61 integers, if they exist.
template <std::size_t n>
inline bool to_integers(const double (&d)[n], std::int64_t (&m)[n]) {
  double largest = 0.0;
  for (double x : d) largest = std::max(largest, std::abs(x));
  if (largest == 0.0) {
    for (std::int64_t& v : m) v = 0;
    return true;
  }
  // |d| < 2^(e + 1); scale by 2^(60 − e) so that |m| < 2^61. Within in_range() the
  // differences lie in [2^-252, 2^201], so the exponent is normal.
  const int e = static_cast<int>(std::bit_cast<std::uint64_t>(largest) >> 52) - 1023;  // ilogb of a normal
  const double scale = std::bit_cast<double>(static_cast<std::uint64_t>(1023 + 60 - e) << 52);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = d[i] * scale;  // exact: a power of two, no overflow or underflow
    const auto v = static_cast<std::int64_t>(x);
    if (static_cast<double>(v) != x) return false;  // finer bits than 2^-s: not one scale
    m[i] = v;
  }
  return true;
}

/// A signed 256-bit integer: hi · 2^128 + lo (two's complement).
struct Int256 {
  unsigned __int128 lo;
  __int128 hi;
};

/// a · b for |a| < 2^127, b ≥ 0 below 2^127.
inline Int256 multiply(__int128 a, unsigned __int128 b) {
  const bool negative = a < 0;
  const unsigned __int128 ua = negative ? static_cast<unsigned __int128>(-a) : static_cast<unsigned __int128>(a);
  using u128 = unsigned __int128;
  const std::uint64_t a0 = static_cast<std::uint64_t>(ua), a1 = static_cast<std::uint64_t>(ua >> 64);
  const std::uint64_t b0 = static_cast<std::uint64_t>(b), b1 = static_cast<std::uint64_t>(b >> 64);
  const u128 p00 = static_cast<u128>(a0) * b0, p01 = static_cast<u128>(a0) * b1;
  const u128 p10 = static_cast<u128>(a1) * b0, p11 = static_cast<u128>(a1) * b1;
  // The middle column: (p00 >> 64) + low(p01) + low(p10), its carry into the high part.
  const u128 middle = (p00 >> 64) + static_cast<std::uint64_t>(p01) + static_cast<std::uint64_t>(p10);
  u128 lo = (middle << 64) | static_cast<std::uint64_t>(p00);
  u128 hi = p11 + (p01 >> 64) + (p10 >> 64) + (middle >> 64);
  if (negative) {  // −x = ~x + 1 over 256 bits
    lo = ~lo + 1;
    hi = ~hi + (lo == 0 ? 1 : 0);
  }
  return {lo, static_cast<__int128>(hi)};
}

inline Int256 add(const Int256& x, const Int256& y) {
  const unsigned __int128 lo = x.lo + y.lo;
  const auto carry = static_cast<__int128>(lo < x.lo ? 1 : 0);
  return {lo, static_cast<__int128>(static_cast<unsigned __int128>(x.hi) + static_cast<unsigned __int128>(y.hi) +
                                    static_cast<unsigned __int128>(carry))};
}

inline int sign(const Int256& x) { return x.hi < 0 ? -1 : (x.hi > 0 || x.lo != 0) ? 1 : 0; }

/// The in-circle sign from the scaled differences (|m| < 2^61): minors below 2^123,
/// lifts below 2^123, each term below 2^246, their sum below 2^248.
inline int in_circle_integer(const std::int64_t (&m)[6]) {
  const __int128 adx = m[0], ady = m[1], bdx = m[2], bdy = m[3], cdx = m[4], cdy = m[5];
  const __int128 bc = bdx * cdy - cdx * bdy, ca = cdx * ady - adx * cdy, ab = adx * bdy - bdx * ady;
  const auto alift = static_cast<unsigned __int128>(adx * adx + ady * ady);
  const auto blift = static_cast<unsigned __int128>(bdx * bdx + bdy * bdy);
  const auto clift = static_cast<unsigned __int128>(cdx * cdx + cdy * cdy);
  return sign(add(add(multiply(bc, alift), multiply(ca, blift)), multiply(ab, clift)));
}

/// The sign of (ax − cx)(by − cy) − (ay − cy)(bx − cx), exact for coordinates
/// in_range(); permanent is the static filter's |l| + |r|. Sets `stage`.
inline int orient(double ax, double ay, double bx, double by, double cx, double cy, double permanent, Stage& stage) {
  const double acx = ax - cx, bcx = bx - cx, acy = ay - cy, bcy = by - cy;
  double acxt, bcxt, acyt, bcyt, unused;
  two_diff(ax, cx, unused, acxt);
  two_diff(bx, cx, unused, bcxt);
  two_diff(ay, cy, unused, acyt);
  two_diff(by, cy, unused, bcyt);
  const bool exact_differences = acxt == 0.0 && bcxt == 0.0 && acyt == 0.0 && bcyt == 0.0;
  if (exact_differences) {
    const double d[4] = {acx, bcy, acy, bcx};
    std::int64_t m[4];
    if (to_integers(d, m)) {  // products below 2^122
      stage = Stage::kInteger;
      const __int128 det = static_cast<__int128>(m[0]) * m[1] - static_cast<__int128>(m[2]) * m[3];
      return det > 0 ? 1 : det < 0 ? -1 : 0;
    }
  }
  double l1, l0, r1, r0, b[4];
  two_product(acx, bcy, l1, l0);
  two_product(acy, bcx, r1, r0);
  two_two_diff(l1, l0, r1, r0, b);
  stage = Stage::kB;
  const double det = estimate(4, b);
  if (std::abs(det) >= kOrientBoundB * permanent && det != 0.0) return det > 0.0 ? 1 : -1;
  if (exact_differences) return sign(4, b);
  // The exact differences as 2-component expansions: (tail, rounded).
  stage = Stage::kExact;
  const double ex[2] = {acxt, acx}, by_[2] = {bcyt, bcy}, ey[2] = {acyt, acy}, bx_[2] = {bcxt, bcx};
  double left[8], right[8], scratch[8], det_e[16];
  const std::size_t llen = product(2, ex, 2, by_, left, scratch);
  const std::size_t rlen = product(2, ey, 2, bx_, right, scratch);
  negate(rlen, right);
  const std::size_t dlen = sum(llen, left, rlen, right, det_e);
  return sign(dlen, det_e);
}

/// The exact stage of in_circle: the differences as 2-component expansions (rounded
/// value and tail), every product in full (out of line: its buffers are 30 KB).
[[gnu::noinline]] inline int in_circle_exact(double adx, double adxt, double ady, double adyt, double bdx, double bdxt,
                                             double bdy, double bdyt, double cdx, double cdxt, double cdy, double cdyt) {
  const double ax2[2] = {adxt, adx}, ay2[2] = {adyt, ady};
  const double bx2[2] = {bdxt, bdx}, by2[2] = {bdyt, bdy};
  const double cx2[2] = {cdxt, cdx}, cy2[2] = {cdyt, cdy};
  struct Buffers {
    double l[8], r[8], s8[8];
    double minor[16], lift[16];
    double term[3][512];
    double s512[512];
    double ab[1024];
    double fin[1536];
  } buf;
  // minor = u·v − w·z (≤ 16 components); lift = x² + y² (≤ 16).
  auto minor = [&](const double* u, const double* v, const double* w, const double* z) {
    const std::size_t llen = product(2, u, 2, v, buf.l, buf.s8);
    const std::size_t rlen = product(2, w, 2, z, buf.r, buf.s8);
    negate(rlen, buf.r);
    return sum(llen, buf.l, rlen, buf.r, buf.minor);
  };
  auto lift = [&](const double* x, const double* y) {
    const std::size_t xlen = product(2, x, 2, x, buf.l, buf.s8);
    const std::size_t ylen = product(2, y, 2, y, buf.r, buf.s8);
    return sum(xlen, buf.l, ylen, buf.r, buf.lift);
  };
  std::size_t len[3];
  const double* const rows[3][6] = {{ax2, ay2, bx2, cy2, cx2, by2}, {bx2, by2, cx2, ay2, ax2, cy2}, {cx2, cy2, ax2, by2, bx2, ay2}};
  for (int k = 0; k < 3; ++k) {
    const double* const* r = rows[k];
    const std::size_t mlen = minor(r[2], r[3], r[4], r[5]);
    const std::size_t flen = lift(r[0], r[1]);
    len[k] = product(mlen, buf.minor, flen, buf.lift, buf.term[k], buf.s512);
  }
  const std::size_t ab_len = sum(len[0], buf.term[0], len[1], buf.term[1], buf.ab);
  const std::size_t fin_len = sum(ab_len, buf.ab, len[2], buf.term[2], buf.fin);
  return sign(fin_len, buf.fin);
}

/// The sign of Shewchuk's incircle determinant of a, b, c, d (> 0: d inside the circle
/// through the counter-clockwise a, b, c), exact for coordinates in_range(); permanent
/// is the static filter's. Sets `stage`.
inline int in_circle(double ax, double ay, double bx, double by, double cx, double cy, double dx, double dy,
                     double permanent, Stage& stage) {
  const double adx = ax - dx, bdx = bx - dx, cdx = cx - dx;
  const double ady = ay - dy, bdy = by - dy, cdy = cy - dy;
  double adxt, bdxt, cdxt, adyt, bdyt, cdyt, unused;
  two_diff(ax, dx, unused, adxt);
  two_diff(bx, dx, unused, bdxt);
  two_diff(cx, dx, unused, cdxt);
  two_diff(ay, dy, unused, adyt);
  two_diff(by, dy, unused, bdyt);
  two_diff(cy, dy, unused, cdyt);
  const bool exact_differences =
      adxt == 0.0 && bdxt == 0.0 && cdxt == 0.0 && adyt == 0.0 && bdyt == 0.0 && cdyt == 0.0;
  if (exact_differences) {
    const double d[6] = {adx, ady, bdx, bdy, cdx, cdy};
    std::int64_t m[6];
    if (to_integers(d, m)) {
      stage = Stage::kInteger;
      return in_circle_integer(m);
    }
  }
  // Stage B: each 2×2 minor exactly (4 components), times the lift exactly.
  double p1, p0, q1, q0;
  double bc[4], ca[4], ab[4];
  two_product(bdx, cdy, p1, p0);
  two_product(cdx, bdy, q1, q0);
  two_two_diff(p1, p0, q1, q0, bc);
  two_product(cdx, ady, p1, p0);
  two_product(adx, cdy, q1, q0);
  two_two_diff(p1, p0, q1, q0, ca);
  two_product(adx, bdy, p1, p0);
  two_product(bdx, ady, q1, q0);
  two_two_diff(p1, p0, q1, q0, ab);
  double t8a[8], t16a[16], t16b[16], adet[32], bdet[32], cdet[32], abdet[64], fin[96];
  auto lifted = [&](const double* minor, double x, double y, double* out) {
    std::size_t len = scale(4, minor, x, t8a);
    const std::size_t xlen = scale(len, t8a, x, t16a);
    len = scale(4, minor, y, t8a);
    const std::size_t ylen = scale(len, t8a, y, t16b);
    return sum(xlen, t16a, ylen, t16b, out);
  };
  const std::size_t alen = lifted(bc, adx, ady, adet);
  const std::size_t blen = lifted(ca, bdx, bdy, bdet);
  const std::size_t clen = lifted(ab, cdx, cdy, cdet);
  const std::size_t ablen = sum(alen, adet, blen, bdet, abdet);
  const std::size_t finlen = sum(ablen, abdet, clen, cdet, fin);
  stage = Stage::kB;
  const double det = estimate(finlen, fin);
  if (std::abs(det) >= kInCircleBoundB * permanent && det != 0.0) return det > 0.0 ? 1 : -1;
  if (exact_differences) return sign(finlen, fin);

  stage = Stage::kExact;
  return in_circle_exact(adx, adxt, ady, adyt, bdx, bdxt, bdy, bdyt, cdx, cdxt, cdy, cdyt);
}

}  // namespace aimpath::surface::detail::expansion
