// The float rounding of the BVH's boxes (src/raycast/float_round.hpp): the branch-free
// step of a ray origin past itself against the next_up(round_up(x)) /
// next_down(round_down(x)) it replaces, bit for bit (the sign of a zero too), and the
// roundings themselves against std::nextafter, and bit for bit against their definition.
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "float_round.hpp"

namespace aimpath::raycast::detail {
namespace {

std::uint32_t bits(float f) { return std::bit_cast<std::uint32_t>(f); }

// Doubles where the rounding changes: zeros, float subnormals and their neighbours, exact
// floats and the doubles next to them, both signs, up to the largest ray origin.
std::vector<double> special_values() {
  std::vector<double> xs = {0.0, -0.0, 1e-300, -1e-300, 1e-46, -1e-46, 1e30, -1e30};
  const float floats[] = {std::numeric_limits<float>::denorm_min(),
                          2 * std::numeric_limits<float>::denorm_min(),
                          3 * std::numeric_limits<float>::denorm_min(),
                          std::numeric_limits<float>::min(),
                          1.0f,
                          0.1f,
                          1e-38f,
                          12345.678f,
                          6378137.0f,
                          1e30f};
  for (const float f : floats)
    for (const double s : {1.0, -1.0}) {
      const double x = s * static_cast<double>(f);
      xs.push_back(x);
      xs.push_back(std::nextafter(x, 2 * x + 1.0));
      xs.push_back(std::nextafter(x, -2 * x - 1.0));
      xs.push_back(x * 0.5);  // half a step: ties of the conversion for subnormals
      xs.push_back(x * 1.5);
    }
  return xs;
}

TEST(FloatRound, OriginStepsEqualTheTwoStepRounding) {
  std::vector<double> xs = special_values();
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-160, 99);  // 2^99 ~ 6e29 < 1e30
  for (int k = 0; k < 200000; ++k) xs.push_back(std::ldexp(mantissa(rng), exponent(rng)));
  for (const double x : xs) {
    if (!(std::abs(x) <= 1e30)) continue;  // beyond any ray origin (detail::kMaxCoordinate)
    EXPECT_EQ(bits(step_up_past(x)), bits(next_up(round_up(x)))) << x;
    EXPECT_EQ(bits(step_down_past(x)), bits(next_down(round_down(x)))) << x;
    // and strictly past x, the property the box test relies on
    EXPECT_GT(static_cast<double>(step_up_past(x)), x) << x;
    EXPECT_LT(static_cast<double>(step_down_past(x)), x) << x;
    if (HasFailure()) return;
  }
}

TEST(FloatRound, RoundingIsDirectedAndTight) {
  std::vector<double> xs = special_values();
  const double dinf = std::numeric_limits<double>::infinity();
  const float inf = std::numeric_limits<float>::infinity();
  const double fmax = std::numeric_limits<float>::max();
  // beyond the float range: ±inf on the outward side, ±max inward; infinities stay
  EXPECT_EQ(round_up(std::nextafter(fmax, dinf)), inf);
  EXPECT_EQ(round_down(std::nextafter(fmax, dinf)), std::numeric_limits<float>::max());
  EXPECT_EQ(round_down(-std::nextafter(fmax, dinf)), -inf);
  EXPECT_EQ(round_up(-std::nextafter(fmax, dinf)), -std::numeric_limits<float>::max());
  EXPECT_EQ(round_up(dinf), inf);
  EXPECT_EQ(round_down(-dinf), -inf);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-160, 127);
  for (int k = 0; k < 100000; ++k) xs.push_back(std::ldexp(mantissa(rng), exponent(rng)));
  for (const double x : xs) {
    const float up = round_up(x), down = round_down(x);
    EXPECT_GE(static_cast<double>(up), x) << x;
    EXPECT_LE(static_cast<double>(down), x) << x;
    // tight: the float below up is below x, the float above down above x
    if (std::isfinite(up)) {
      EXPECT_LT(static_cast<double>(std::nextafter(up, -inf)), x) << x;
      EXPECT_EQ(bits(next_up(up)), bits(std::nextafter(up, inf))) << x;
    }
    if (std::isfinite(down)) {
      EXPECT_GT(static_cast<double>(std::nextafter(down, inf)), x) << x;
      EXPECT_EQ(next_down(down), std::nextafter(down, -inf)) << x;
    }
    if (HasFailure()) return;
  }
}

// The roundings as defined (the nearest float, one std::nextafter step outwards when it
// is on the wrong side of x and finite), with branches: round_up and round_down compute
// them without, and must give the same bits for every double.
float round_up_by_definition(double x) {
  const float f = static_cast<float>(x);
  if (static_cast<double>(f) < x && std::isfinite(f))
    return std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

float round_down_by_definition(double x) {
  const float f = static_cast<float>(x);
  if (static_cast<double>(f) > x && std::isfinite(f))
    return std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

TEST(FloatRound, RoundingEqualsItsDefinitionBitForBit) {
  std::vector<double> xs = special_values();
  const double dinf = std::numeric_limits<double>::infinity();
  const double fmax = std::numeric_limits<float>::max();
  for (const double x : {dinf, -dinf, std::nan(""), -std::nan(""), fmax, -fmax,
                         std::nextafter(fmax, dinf), -std::nextafter(fmax, dinf), 1e300, -1e300})
    xs.push_back(x);
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-160, 140);  // past the float range too
  for (int k = 0; k < 200000; ++k) xs.push_back(std::ldexp(mantissa(rng), exponent(rng)));
  for (const double x : xs) {
    EXPECT_EQ(bits(round_up(x)), bits(round_up_by_definition(x))) << x;
    EXPECT_EQ(bits(round_down(x)), bits(round_down_by_definition(x))) << x;
    if (HasFailure()) return;
  }
}

TEST(FloatRound, NonNegativeRoundingEqualsRoundUp) {
  std::vector<double> xs;
  for (const double x : special_values())
    if (!std::signbit(x)) xs.push_back(x);
  const double dinf = std::numeric_limits<double>::infinity();
  const double fmax = std::numeric_limits<float>::max();
  for (const double x : {dinf, fmax, std::nextafter(fmax, dinf), std::nextafter(fmax, 0.0),
                         1e300, -0.0})
    xs.push_back(x);
  std::mt19937_64 rng(18);
  std::uniform_real_distribution<double> mantissa(0.0, 1.0);
  std::uniform_int_distribution<int> exponent(-160, 140);
  for (int k = 0; k < 200000; ++k) xs.push_back(std::ldexp(mantissa(rng), exponent(rng)));
  for (const double x : xs) {
    EXPECT_EQ(bits(round_up_non_negative(x)), bits(round_up(x))) << x;
    if (HasFailure()) return;
  }
}

}  // namespace
}  // namespace aimpath::raycast::detail
