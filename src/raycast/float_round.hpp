// Rounding between double and float for the BVH's conservative float boxes: the next
// float up or down, double -> float rounded down or up, and the ray origin's one step
// past itself. Private to src/raycast (the BVH; tested in float_round_test.cpp).
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace aimpath::raycast::detail {

// The next float towards +inf / -inf, for finite x (cheaper than std::nextafter).
inline float next_up(float x) {
  if (x == 0.0f) return std::numeric_limits<float>::denorm_min();
  const auto bits = std::bit_cast<std::uint32_t>(x);
  return std::bit_cast<float>(x > 0.0f ? bits + 1 : bits - 1);
}

inline float next_down(float x) { return -next_up(-x); }

// Floats in the order of the reals as integers (key; -0 and +0 both 0), so that a step
// to the next float is one added to or taken from the key; from_key turns a key back into
// a float, zero as -0 when it was reached by a step up and as +0 by a step down (as
// next_up and next_down give). Unsigned arithmetic: no overflow even for a NaN's bits.
inline std::int32_t float_key(float f) {
  const auto bits = std::bit_cast<std::uint32_t>(f);
  const std::uint32_t magnitude = bits & 0x7fffffffu;
  return static_cast<std::int32_t>((bits >> 31) != 0 ? 0u - magnitude : magnitude);
}

template <bool kStepUp>
inline float from_key(std::int32_t k) {
  const bool positive = kStepUp ? k > 0 : k >= 0;
  const auto u = static_cast<std::uint32_t>(k);
  return std::bit_cast<float>(positive ? u : 0x80000000u | (0u - u));
}

inline std::int32_t key_plus(std::int32_t k, std::uint32_t n) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(k) + n);
}

// next_up(round_up(x)) and next_down(round_down(x)) for |x| <= 1e30 (a ray origin,
// detail::kMaxCoordinate), the same bits, without branches.
inline float step_up_past(double x) {
  const float f = static_cast<float>(x);
  return from_key<true>(key_plus(float_key(f), static_cast<double>(f) < x ? 2u : 1u));
}

inline float step_down_past(double x) {
  const float f = static_cast<float>(x);
  return from_key<false>(key_plus(float_key(f), static_cast<double>(f) > x ? 0u - 2u : 0u - 1u));
}

// double -> float rounded up / down (±inf beyond the float range), without branches: the
// BVH's build rounds six values a triangle, and a ray's traversal its t_max at each
// nearer hit, each way a coin toss to a branch predictor. round_up keeps f, the nearest
// float, unless f < x (and f finite), when it takes next_up(f)'s bits: the smallest
// subnormal from a zero, else one step away from or towards zero by the sign.
inline float round_up(double x) {
  const float f = static_cast<float>(x);
  const auto bits = std::bit_cast<std::uint32_t>(f);
  const std::uint32_t up =
      (bits & 0x7fffffffu) == 0 ? 1u : bits + 1u - ((bits >> 31) << 1);
  const std::uint32_t step =
      0u - static_cast<std::uint32_t>((static_cast<double>(f) < x) & std::isfinite(f));
  return std::bit_cast<float>((up & step) | (bits & ~step));
}

// round_up(x) for x >= 0 (a ray's t_max in the traversal; -0 too): the bits of the
// nearest float, plus one when that float is below x (from +0 the step gives the smallest
// subnormal, from the largest float +inf; an infinite float is never below x).
inline float round_up_non_negative(double x) {
  const float f = static_cast<float>(x);
  return std::bit_cast<float>(std::bit_cast<std::uint32_t>(f) +
                              static_cast<std::uint32_t>(static_cast<double>(f) < x));
}

// round_down(x) is -round_up(-x), bit for bit (the conversion rounds to nearest, the same
// both ways).
inline float round_down(double x) { return -round_up(-x); }

}  // namespace aimpath::raycast::detail
