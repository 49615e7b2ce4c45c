#include "aimpath/cloud/outlier_removal.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

constexpr std::size_t kSide = 30;        // 30 × 30 grid on the plane z = 0
constexpr double kStep = 0.1;            // grid spacing (m)
constexpr std::size_t kOutliers = 20;    // planted 1-3 m above the plane
constexpr std::size_t kNeighbours = 10;  // k
constexpr double kStdRatio = 1.0;

// Inliers on a jittered grid, then outliers uniform in a box well above the plane.
PointCloud plane_with_outliers(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);
  PointCloud c;
  for (std::size_t r = 0; r < kSide; ++r)
    for (std::size_t col = 0; col < kSide; ++col)
      c.points.emplace_back(kStep * col + jitter(rng), kStep * r + jitter(rng), jitter(rng));
  std::uniform_real_distribution<double> ux(0.0, 3.0), uz(1.0, 3.0);
  for (std::size_t i = 0; i < kOutliers; ++i) c.points.emplace_back(ux(rng), ux(rng), uz(rng));
  c.width = c.points.size();
  return c;
}

// PCL's rule, O(n^2): mean distance to the k nearest other points, cut at
// mean + ratio · sample stddev. Returns the kept indices.
std::set<std::size_t> reference_kept(const PointCloud& c, std::size_t k, double ratio) {
  const std::size_t n = c.size();
  std::vector<double> mean(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> d;
    for (std::size_t j = 0; j < n; ++j)
      if (j != i) d.push_back((c.points[i] - c.points[j]).norm());
    std::sort(d.begin(), d.end());
    double s = 0;
    for (std::size_t j = 0; j < k; ++j) s += d[j];
    mean[i] = s / static_cast<double>(k);
  }
  double m = 0;
  for (double v : mean) m += v;
  m /= static_cast<double>(n);
  double sq = 0;
  for (double v : mean) sq += (v - m) * (v - m);
  const double cut = m + ratio * std::sqrt(sq / static_cast<double>(n - 1));
  std::set<std::size_t> kept;
  for (std::size_t i = 0; i < n; ++i)
    if (mean[i] <= cut) kept.insert(i);
  return kept;
}

TEST(StatisticalOutliers, PlantedOutliersRemovedAndInliersKept) {
  const PointCloud c = plane_with_outliers(21);
  const OutlierRemoval out = remove_statistical_outliers(c, kNeighbours, kStdRatio);
  EXPECT_EQ(out.removed, kOutliers);
  ASSERT_EQ(out.cloud.size(), kSide * kSide);
  EXPECT_EQ(out.cloud.width, kSide * kSide);
  for (std::size_t i = 0; i < out.cloud.size(); ++i) {
    EXPECT_EQ(out.cloud.points[i], c.points[i]) << "inlier " << i << " moved or dropped";
  }
}

TEST(StatisticalOutliers, MatchesBruteForcePclRule) {
  // A tighter ratio cuts into the inliers too (grid edges): the kept set must still be
  // exactly the brute-force one.
  const PointCloud c = plane_with_outliers(22);
  for (double ratio : {-0.5, 0.0, 0.3, 2.0}) {
    const auto ref = reference_kept(c, 6, ratio);
    const OutlierRemoval out = remove_statistical_outliers(c, 6, ratio);
    ASSERT_EQ(out.cloud.size(), ref.size()) << "ratio " << ratio;
    EXPECT_EQ(out.removed, c.size() - ref.size());
    std::size_t j = 0;
    for (std::size_t i : ref) EXPECT_EQ(out.cloud.points[j++], c.points[i]);
  }
}

TEST(StatisticalOutliers, OrganizedInputInvalidatesInsteadOfDropping) {
  PointCloud c = plane_with_outliers(23);
  c.points.resize(kSide * kSide);
  c.width = kSide;
  c.height = kSide;
  const std::vector<std::size_t> planted = {0, 77, 455, 899};
  for (std::size_t i : planted) c.points[i].z() += 2.0;
  c.points[300] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  // already invalid
  const OutlierRemoval out = remove_statistical_outliers(c, 8, kStdRatio);
  EXPECT_EQ(out.removed, planted.size());
  ASSERT_EQ(out.cloud.size(), c.size());
  EXPECT_EQ(out.cloud.width, kSide);
  EXPECT_EQ(out.cloud.height, kSide);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const bool invalid = std::find(planted.begin(), planted.end(), i) != planted.end() || i == 300;
    if (invalid) {
      EXPECT_TRUE(std::isnan(out.cloud.points[i].x())) << "grid place " << i;
    } else {
      EXPECT_EQ(out.cloud.points[i], c.points[i]) << "grid place " << i;
    }
  }
}

TEST(StatisticalOutliers, TinyCloudsUseTheNeighboursThereAre) {
  PointCloud c;
  c.points = {Vec3(0, 0, 0)};
  c.width = 1;
  EXPECT_EQ(remove_statistical_outliers(c, 5, 1.0).cloud.size(), 1u);
  c.points = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.1, 0)};
  c.width = 3;
  const OutlierRemoval out = remove_statistical_outliers(c, 50, 1.0);
  EXPECT_EQ(out.cloud.size() + out.removed, 3u);
  EXPECT_TRUE(remove_statistical_outliers(PointCloud{}, 5, 1.0).cloud.empty());
}

TEST(StatisticalOutliers, RejectsBadArgumentsNamingThem) {
  const PointCloud c = plane_with_outliers(24);
  try {
    remove_statistical_outliers(c, 0, 1.0);
    ADD_FAILURE() << "accepted k = 0";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("k:"), std::string::npos) << e.what();
  }
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    try {
      remove_statistical_outliers(c, 5, bad);
      ADD_FAILURE() << "accepted std_ratio " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("std_ratio"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace aimpath::cloud
