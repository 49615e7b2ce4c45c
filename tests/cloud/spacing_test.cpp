#include "aimpath/cloud/spacing.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

TEST(EstimateSpacing, RegularGridGivesItsStep) {
  // Every point of a square grid has its nearest neighbour exactly one step away.
  PointCloud c;
  for (int r = 0; r < 40; ++r)
    for (int col = 0; col < 40; ++col) c.points.emplace_back(0.25 * col, 0.25 * r, 3.0);
  c.width = c.points.size();
  EXPECT_NEAR(estimate_spacing(c), 0.25, 1e-12);
}

TEST(EstimateSpacing, MatchesBruteForceMedianOnRandomPoints) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud c;
  for (int i = 0; i < 1001; ++i) c.points.emplace_back(u(rng), u(rng), u(rng));
  c.width = c.points.size();
  std::vector<double> nn;
  for (std::size_t i = 0; i < c.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < c.size(); ++j)
      if (j != i) best = std::min(best, (c.points[i] - c.points[j]).norm());
    nn.push_back(best);
  }
  std::sort(nn.begin(), nn.end());
  EXPECT_DOUBLE_EQ(estimate_spacing(c), nn[500]);  // 1001 points: the middle one, no sampling
}

TEST(EstimateSpacing, SampledEstimateIsSeededAndClose) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud c;
  for (int i = 0; i < 20000; ++i) c.points.emplace_back(u(rng), u(rng), 0.0);
  c.width = c.points.size();
  const double full = estimate_spacing(c, {.max_samples = 20000, .seed = 1});
  const double a = estimate_spacing(c, {.max_samples = 2000, .seed = 9});
  const double b = estimate_spacing(c, {.max_samples = 2000, .seed = 9});
  EXPECT_EQ(a, b);
  // A median of 2000 samples: its standard error is a few per cent of the value.
  EXPECT_NEAR(a, full, 0.05 * full);
}

TEST(EstimateSpacing, DuplicatesCountAsZeroAndNaNIsSkipped) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PointCloud c;
  c.width = 3;
  c.height = 2;
  c.points = {Vec3(0, 0, 0), Vec3(0, 0, 0), Vec3(nan, 0, 0), Vec3(0, 0, 0), Vec3(5, 0, 0), Vec3(nan, nan, nan)};
  EXPECT_EQ(estimate_spacing(c), 0.0);  // nearest distances 0, 0, 0, 5: median 0
}

TEST(EstimateSpacing, FewerThanTwoPointsIsAProcessingError) {
  PointCloud c;
  c.points = {Vec3(1, 2, 3)};
  c.width = 1;
  EXPECT_THROW(estimate_spacing(c), ProcessingError);
  EXPECT_THROW(estimate_spacing(PointCloud{}), ProcessingError);
}

}  // namespace
}  // namespace aimpath::cloud
