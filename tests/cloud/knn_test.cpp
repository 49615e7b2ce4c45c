#include "aimpath/cloud/knn.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace aimpath::cloud {
namespace {

PointCloud random_cloud(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), 0.5 * u(rng));
  c.width = n;
  return c;
}

// O(n) reference: every finite point sorted by squared distance (index breaks ties).
std::vector<Neighbour> brute_force(const PointCloud& c, const Vec3& q) {
  std::vector<Neighbour> all;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.points[i].allFinite()) all.push_back({i, (c.points[i] - q).squaredNorm()});
  }
  std::sort(all.begin(), all.end(), [](const Neighbour& a, const Neighbour& b) {
    return a.distance_sq != b.distance_sq ? a.distance_sq < b.distance_sq : a.index < b.index;
  });
  return all;
}

TEST(KnnIndex, KnnMatchesBruteForceOn2000SeededPoints) {
  const PointCloud c = random_cloud(2000, 7);
  const KnnIndex index(c);
  ASSERT_EQ(index.size(), 2000u);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int trial = 0; trial < 200; ++trial) {
    // Half the queries are cloud points (self at distance 0), half are free points.
    const Vec3 q = trial % 2 == 0 ? c.points[static_cast<std::size_t>(trial) * 7] : Vec3(u(rng), u(rng), u(rng));
    const std::size_t k = 1 + static_cast<std::size_t>(trial % 25);
    const auto got = index.knn(q, k);
    const auto ref = brute_force(c, q);
    ASSERT_EQ(got.size(), k);
    for (std::size_t i = 0; i < k; ++i) {
      // Continuous random coordinates: distance ties have probability zero.
      EXPECT_EQ(got[i].index, ref[i].index) << "trial " << trial << " rank " << i;
      EXPECT_DOUBLE_EQ(got[i].distance_sq, ref[i].distance_sq);
    }
  }
}

TEST(KnnIndex, RadiusMatchesBruteForceOn2000SeededPoints) {
  const PointCloud c = random_cloud(2000, 8);
  const KnnIndex index(c);
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Vec3 q(u(rng), u(rng), u(rng));
    const double r = 0.05 + 0.002 * trial;
    const auto got = index.radius(q, r);
    std::vector<Neighbour> ref;
    for (const Neighbour& nb : brute_force(c, q)) {
      if (nb.distance_sq <= r * r) ref.push_back(nb);
    }
    ASSERT_EQ(got.size(), ref.size()) << "trial " << trial;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].index, ref[i].index);
      EXPECT_DOUBLE_EQ(got[i].distance_sq, ref[i].distance_sq);
    }
  }
}

TEST(KnnIndex, RadiusIsInclusiveAtTheExactDistance) {
  PointCloud c;
  c.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 2, 0)};
  c.width = 3;
  const KnnIndex index(c);
  const auto got = index.radius(Vec3::Zero(), 1.0);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].index, 0u);
  EXPECT_EQ(got[1].index, 1u);
  EXPECT_TRUE(index.radius(Vec3::Zero(), -1.0).empty());
}

TEST(KnnIndex, OrganizedCloudSkipsNaNAndReportsGridIndices) {
  PointCloud c;
  c.width = 3;
  c.height = 2;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  c.points = {Vec3(0, 0, 0), Vec3(nan, nan, nan), Vec3(2, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(nan, 0, 0)};
  const KnnIndex index(c);
  ASSERT_EQ(index.size(), 4u);
  EXPECT_EQ(index.cloud_index(1), 2u);
  const auto got = index.knn(Vec3(1.1, 1.0, 0.0), 10);
  ASSERT_EQ(got.size(), 4u);  // k larger than the index: every point, nearest first
  EXPECT_EQ(got[0].index, 4u);
  for (const Neighbour& nb : got) {
    EXPECT_NE(nb.index, 1u);
    EXPECT_NE(nb.index, 5u);
  }
}

TEST(KnnIndex, EmptyCloudAnswersNothing) {
  const KnnIndex index(PointCloud{});
  EXPECT_TRUE(index.empty());
  EXPECT_TRUE(index.knn(Vec3::Zero(), 3).empty());
  EXPECT_TRUE(index.radius(Vec3::Zero(), 1.0).empty());
}

TEST(KnnIndex, OutlivesTheCloudItWasBuiltFrom) {
  auto c = std::make_unique<PointCloud>(random_cloud(50, 3));
  const Vec3 first = c->points[0];
  const KnnIndex index(*c);
  c.reset();
  const auto got = index.knn(first, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].index, 0u);
  EXPECT_EQ(got[0].distance_sq, 0.0);
}

}  // namespace
}  // namespace aimpath::cloud
