// The private Hilbert ordering used for Delaunay insertion, against the curve's defining
// properties: it visits every cell of a 2^k × 2^k corner square in the first 4^k steps,
// each step to an edge neighbour; and the ordering is a stable sort by that index.
#include "hilbert_order.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::surface::detail {
namespace {

std::vector<std::uint32_t> hilbert_order_xy(const std::vector<Vec3>& points) {
  return hilbert_order(points.size(), [&](std::size_t i) { return std::pair(points[i].x(), points[i].y()); });
}

TEST(HilbertOrder, CornerSquareIsAContinuousPath) {
  constexpr std::uint32_t kSide = 256;  // the first 4^8 steps of the order-16 curve
  std::vector<std::array<std::uint32_t, 2>> cell_at(kSide * kSide, {UINT32_MAX, UINT32_MAX});
  for (std::uint32_t y = 0; y < kSide; ++y) {
    for (std::uint32_t x = 0; x < kSide; ++x) {
      const std::uint32_t d = hilbert_index(x, y);
      ASSERT_LT(d, kSide * kSide) << "cell " << x << ", " << y;
      ASSERT_EQ(cell_at[d][0], UINT32_MAX) << "index " << d << " visited twice";
      cell_at[d] = {x, y};
    }
  }
  EXPECT_EQ(cell_at[0], (std::array<std::uint32_t, 2>{0, 0}));
  for (std::size_t d = 1; d < cell_at.size(); ++d) {
    const long dx = std::labs(static_cast<long>(cell_at[d][0]) - static_cast<long>(cell_at[d - 1][0]));
    const long dy = std::labs(static_cast<long>(cell_at[d][1]) - static_cast<long>(cell_at[d - 1][1]));
    ASSERT_EQ(dx + dy, 1) << "step " << d;
  }
}

TEST(HilbertOrder, WholeCurveStepsToNeighbours) {
  // Across the full grid, sampled: consecutive indices d, d+1 are edge neighbours. The
  // index is a bijection, so walk it by inverting on random 4×4 blocks' cells.
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::uint32_t> coord(0, 65535);
  for (int trial = 0; trial < 2000; ++trial) {
    const std::uint32_t x = coord(rng), y = coord(rng);
    const std::uint32_t d = hilbert_index(x, y);
    if (d == UINT32_MAX) continue;
    // The successor is one of the four neighbours.
    int found = 0;
    const int steps[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& s : steps) {
      const long nx = static_cast<long>(x) + s[0], ny = static_cast<long>(y) + s[1];
      if (nx < 0 || ny < 0 || nx > 65535 || ny > 65535) continue;
      found += hilbert_index(static_cast<std::uint32_t>(nx), static_cast<std::uint32_t>(ny)) == d + 1;
    }
    ASSERT_EQ(found, 1) << "cell " << x << ", " << y;
  }
}

// Both sorts: by comparison below kHilbertRadixMin points, by radix from there on.
TEST(HilbertOrder, OrderIsAStableSortByIndex) {
  for (const std::size_t n : {std::size_t{1000}, kHilbertRadixMin - 1, kHilbertRadixMin, std::size_t{20000}}) {
    SCOPED_TRACE(n);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-3.0, 7.0);
    std::vector<Vec3> points(n);
    for (Vec3& p : points) p = Vec3(u(rng), 0.25 * u(rng), u(rng));
    points[17] = points[3];  // a duplicate keeps its input order
    const std::vector<std::uint32_t> order = hilbert_order_xy(points);
    ASSERT_EQ(order.size(), points.size());
    std::vector<std::uint32_t> seen(order);
    std::sort(seen.begin(), seen.end());
    std::vector<std::uint32_t> all(points.size());
    std::iota(all.begin(), all.end(), 0u);
    ASSERT_EQ(seen, all);  // a permutation

    // The reference: a stable sort by the curve index over the same bounding square.
    double x0 = points[0].x(), x1 = x0, y0 = points[0].y(), y1 = y0;
    for (const Vec3& p : points) x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
    const double scale = 65535.0 / std::max(x1 - x0, y1 - y0);
    auto key = [&](std::uint32_t i) {
      return hilbert_index(static_cast<std::uint32_t>((points[i].x() - x0) * scale), static_cast<std::uint32_t>((points[i].y() - y0) * scale));
    };
    std::vector<std::uint32_t> reference = all;
    std::stable_sort(reference.begin(), reference.end(), [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
    EXPECT_EQ(order, reference);
  }
}

TEST(HilbertOrder, DegenerateInputs) {
  EXPECT_TRUE(hilbert_order_xy({}).empty());
  const std::vector<Vec3> same(5, Vec3(1, 2, 3));
  EXPECT_EQ(hilbert_order_xy(same), (std::vector<std::uint32_t>{0, 1, 2, 3, 4}));
}

// brio_order (the mesher's insertion order): rounds of a coordinate-hash sample, each in
// Hilbert order.
std::vector<std::uint32_t> brio_order_xy(const std::vector<Vec3>& points) {
  return brio_order(points.size(), [&](std::size_t i) { return std::pair(points[i].x(), points[i].y()); });
}

TEST(BrioOrder, RoundsBySize) {
  EXPECT_EQ(brio_last_round(0), 0u);
  EXPECT_EQ(brio_last_round(8 * kBrioFirstRound - 1), 0u);
  EXPECT_EQ(brio_last_round(8 * kBrioFirstRound), 1u);
  EXPECT_EQ(brio_last_round(64 * kBrioFirstRound), 2u);
  EXPECT_EQ(brio_last_round(1000000), 3u);
  EXPECT_EQ(brio_last_round(std::size_t{1} << 40), 7u);  // the round field's 3 bits
}

TEST(BrioOrder, SmallInputsAreHilbertOrder) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> points(8 * kBrioFirstRound - 1);
  for (Vec3& p : points) p = Vec3(u(rng), u(rng), 0.0);
  EXPECT_EQ(brio_order_xy(points), hilbert_order_xy(points));
  EXPECT_TRUE(brio_order_xy({}).empty());
}

TEST(BrioOrder, RoundsAreSpreadSamplesEachInHilbertOrder) {
  constexpr std::size_t kN = 200000;  // rounds 0..2
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<Vec3> points(kN);
  for (Vec3& p : points) p = Vec3(u(rng), u(rng), 0.0);
  const unsigned last = brio_last_round(kN);
  ASSERT_EQ(last, 2u);
  const std::vector<std::uint32_t> order = brio_order_xy(points);
  std::vector<std::uint32_t> seen(order);
  std::sort(seen.begin(), seen.end());
  std::vector<std::uint32_t> all(kN);
  std::iota(all.begin(), all.end(), 0u);
  ASSERT_EQ(seen, all);  // a permutation
  const std::vector<std::uint32_t> curve = hilbert_keys(kN, [&](std::size_t i) { return std::pair(points[i].x(), points[i].y()); });
  std::vector<std::size_t> in_round(last + 1, 0);
  std::vector<std::array<std::size_t, 4>> quadrant(last + 1, {0, 0, 0, 0});
  for (std::size_t k = 0; k < kN; ++k) {
    const std::uint32_t i = order[k];
    const unsigned r = brio_round(points[i].x(), points[i].y(), last);
    ++in_round[r];
    ++quadrant[r][(points[i].x() >= 5.0 ? 1 : 0) + (points[i].y() >= 5.0 ? 2 : 0)];
    if (k == 0) continue;
    const std::uint32_t h = order[k - 1];
    const unsigned r_before = brio_round(points[h].x(), points[h].y(), last);
    ASSERT_LE(r_before, r) << "place " << k;  // rounds in turn
    if (r_before == r) {
      ASSERT_LE(curve[h] >> 3, curve[i] >> 3) << "place " << k;  // Hilbert order in a round
      if (curve[h] >> 3 == curve[i] >> 3) {
        ASSERT_LT(h, i);  // stable
      }
    }
  }
  // Round sizes: 1/64, 7/64, 7/8 of the points. Tolerance: 10 % of each expectation,
  // over 7 binomial standard deviations for the smallest (3125 ± 55).
  const double expected[3] = {kN / 64.0, kN * 7.0 / 64.0, kN * 7.0 / 8.0};
  for (unsigned r = 0; r <= last; ++r) {
    EXPECT_NEAR(static_cast<double>(in_round[r]), expected[r], 0.1 * expected[r]) << "round " << r;
    // Each round spreads over the whole square: every quadrant gets a fair share (a
    // quarter ± 20 %).
    for (std::size_t q = 0; q < 4; ++q) EXPECT_NEAR(static_cast<double>(quadrant[r][q]), in_round[r] / 4.0, 0.2 * in_round[r] / 4.0);
  }
}

TEST(BrioOrder, EqualCoordinatesShareARoundAndKeepInputOrder) {
  // Copies of points (and ±0, which compare equal) land in one round, next to each
  // other in input order: the mesher keeps the last copy.
  EXPECT_EQ(brio_round(0.0, 1.5, 7), brio_round(-0.0, 1.5, 7));
  EXPECT_EQ(brio_round(2.5, -0.0, 7), brio_round(2.5, 0.0, 7));
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> points(20000);
  for (Vec3& p : points) p = Vec3(u(rng), u(rng), 0.0);
  points[0].x() = 0.0;
  for (std::size_t i = 0; i < 1000; ++i) points[10000 + 7 * i] = points[3 * i];  // later copies
  points[19999] = Vec3(-0.0, points[0].y(), 0.0);
  const std::vector<std::uint32_t> order = brio_order_xy(points);
  std::vector<std::size_t> place(points.size());
  for (std::size_t k = 0; k < order.size(); ++k) place[order[k]] = k;
  for (std::size_t i = 0; i < 1000; ++i) {
    ASSERT_LT(place[3 * i], place[10000 + 7 * i]) << i;
    // Nothing between a point and its copy but points of the same curve cell.
    for (std::size_t k = place[3 * i] + 1; k < place[10000 + 7 * i]; ++k) {
      const Vec3& p = points[order[k]];
      ASSERT_EQ(brio_round(p.x(), p.y(), 1), brio_round(points[3 * i].x(), points[3 * i].y(), 1));
    }
  }
  EXPECT_LT(place[0], place[19999]);
}

}  // namespace
}  // namespace aimpath::surface::detail
