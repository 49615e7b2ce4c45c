// The normals' cell grid (src/cloud/normals_grid.hpp) against brute force: its radius
// queries and gathers return exactly the points within the radius (the same squared
// distances, bit for bit), dense and sparse grids, non-finite points left out; its seeds
// are one point per occupied sub-cube.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

// The header's definitions are in an unnamed namespace (one copy per file that includes
// it); this test uses some of them only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include "normals_grid.hpp"
#pragma GCC diagnostic pop

namespace aimpath::cloud {
namespace {

std::vector<Vec3> scan(std::size_t n, double width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, width);
  std::normal_distribution<double> noise(0.0, 0.003);
  std::vector<Vec3> p;
  for (std::size_t i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0.05 * std::sin(u(rng)) + noise(rng));
  return p;
}

// (index, squared distance) of every finite point within r of q.
std::set<std::pair<std::uint32_t, double>> brute_force(const std::vector<Vec3>& points, const Vec3& q, double r) {
  std::set<std::pair<std::uint32_t, double>> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    const double d_sq = (points[i] - q).squaredNorm();
    if (d_sq <= r * r) out.insert({static_cast<std::uint32_t>(i), d_sq});
  }
  return out;
}

void check_queries(const std::vector<Vec3>& points, double cell, std::uint64_t seed) {
  const Grid grid(points, cell);
  ASSERT_TRUE(grid.usable());
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
  std::vector<Neighbour> slots;
  Work w;
  std::size_t found = 0;
  for (int k = 0; k < 300; ++k) {
    const Vec3& q = points[pick(rng)];
    if (!q.allFinite()) continue;
    for (const double r : {cell, 0.6 * cell}) {
      const auto expected = brute_force(points, q, r);
      grid.radius_slots(q, r, slots);
      std::set<std::pair<std::uint32_t, double>> got;
      for (const Neighbour& n : slots) got.insert({grid.order()[n.index], n.distance_sq});
      ASSERT_EQ(got, expected) << "query " << k << " r " << r;
      ASSERT_EQ(slots.size(), expected.size());  // no point twice
      grid.gather(q, r, w);
      std::set<std::pair<std::uint32_t, double>> gathered;
      ASSERT_EQ(w.x.size(), w.nbrs.size());
      ASSERT_EQ(w.spatial.size(), w.nbrs.size());
      for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
        gathered.insert({static_cast<std::uint32_t>(w.nbrs[j].index), w.nbrs[j].distance_sq});
        const Vec3 d = points[w.nbrs[j].index] - q;
        ASSERT_EQ(w.x[j], d.x());
        ASSERT_EQ(w.y[j], d.y());
        ASSERT_EQ(w.z[j], d.z());
        ASSERT_EQ(w.spatial[j], spatial_weight(w.nbrs[j].distance_sq, r * r));
      }
      ASSERT_EQ(gathered, expected);
      found += expected.size();
    }
  }
  EXPECT_GT(found, 1000u);  // not vacuous
}

TEST(NormalsGrid, DenseGridQueriesEqualBruteForce) {
  std::vector<Vec3> points = scan(20000, 2.0, 1);  // ~70 points per 5 cm cell
  points[17] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  points[99].z() = std::numeric_limits<double>::infinity();
  check_queries(points, 0.05, 2);
}

TEST(NormalsGrid, SparseGridQueriesEqualBruteForce) {
  // clusters far apart: the box holds many more cells than points (sorted keys)
  std::vector<Vec3> points;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int c = 0; c < 40; ++c) {
    const Vec3 centre(500.0 * u(rng), 500.0 * u(rng), 10.0 * u(rng));
    for (int k = 0; k < 100; ++k) points.push_back(centre + 0.1 * Vec3(u(rng), u(rng), u(rng)));
  }
  check_queries(points, 0.04, 4);
}

TEST(NormalsGrid, TooWideACloudIsNotGridded) {
  const std::vector<Vec3> points = {Vec3(0, 0, 0), Vec3(1e6, 0, 0), Vec3(0, 1, 0)};
  EXPECT_FALSE(Grid(points, 0.01).usable());  // beyond 2^21 cells along x: the KD-tree's
}

TEST(NormalsGrid, SeedsAreOnePointPerOccupiedSubCube) {
  const std::vector<Vec3> points = scan(5000, 1.0, 5);
  const double cell = 0.05;
  const Grid grid(points, cell);
  const Grid seeds = grid.lattice(2);
  std::set<std::uint32_t> chosen(seeds.order().begin(), seeds.order().end());
  ASSERT_EQ(chosen.size(), seeds.order().size());
  // every point has a seed in its sub-cube of edge cell / 2 (seed and point in the same
  // sub-cube are closer than its diagonal), and seeds are fewer than points
  std::vector<Neighbour> near;
  const double diagonal = std::sqrt(3.0) * cell / 2.0;
  for (std::size_t i = 0; i < points.size(); i += 7) {
    seeds.radius_slots(points[i], std::min(cell, diagonal), near);
    EXPECT_FALSE(near.empty()) << i;
  }
  EXPECT_LT(seeds.order().size(), points.size());
  EXPECT_GT(seeds.order().size(), points.size() / 10);
}

}  // namespace
}  // namespace aimpath::cloud
