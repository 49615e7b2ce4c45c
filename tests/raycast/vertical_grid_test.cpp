// The vertical grid against the brute-force reference: heightfields (with rays exactly
// through vertices and edges), overlapping soups (several surfaces over one point), a
// closed cube seen from above and below, georeferenced coordinates, and bad input.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "aimpath/core/error.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/vertical_grid.hpp"
#include "test_meshes.hpp"

namespace aimpath::raycast {
namespace {

using testing::cube_mesh;
using testing::expect_same;
using testing::grid_mesh;
using testing::random_soup;

Ray vertical(double x, double y, double z, double dz) {
  Ray ray;
  ray.origin = Vec3(x, y, z);
  ray.direction = Vec3(0.0, 0.0, dz);
  return ray;
}

// n random vertical rays over the mesh's (x, y) box and a margin around it, downwards
// from above and upwards from below; returns the number of hits.
int check_random_rays(const TriangleMesh& mesh, const VerticalGrid& grid, int n, std::uint32_t seed) {
  Vec3 lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const Vec3& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3 size = hi - lo;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-0.1, 1.1);
  int hits = 0;
  for (int k = 0; k < n; ++k) {
    const double x = lo.x() + size.x() * unit(rng), y = lo.y() + size.y() * unit(rng);
    const bool down = k % 2 == 0;
    const Ray ray = vertical(x, y, down ? hi.z() + 1.0 : lo.z() - 1.0, down ? -0.7 : 1.3);
    const auto expected = first_hit_brute_force(mesh, ray);
    expect_same(grid.first_hit(ray), expected, "ray " + std::to_string(k));
    if (::testing::Test::HasFailure()) return hits;
    hits += expected.has_value();
  }
  return hits;
}

TEST(VerticalGrid, MatchesBruteForceOnRandomHeightfields) {
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> h(-0.3, 0.3);
    const TriangleMesh mesh = grid_mesh(33, 33, 0.3, [&](int, int) { return h(rng); });
    const VerticalGrid grid(mesh);
    EXPECT_GT(check_random_rays(mesh, grid, 20000, 10 + seed), 20000 * 0.6);
  }
}

// Overlapping triangles stand for overhangs and several objects: the nearest one wins,
// the same one as the reference, for every cell size.
TEST(VerticalGrid, MatchesBruteForceOnOverlappingSoups) {
  for (const double factor : {0.25, 1.0, 4.0}) {
    SCOPED_TRACE("cell factor " + std::to_string(factor));
    const TriangleMesh mesh = random_soup(3000, 10.0, 0.8, 7);
    const VerticalGrid grid(mesh, factor);
    EXPECT_GT(check_random_rays(mesh, grid, 20000, 3), 2000);
  }
}

// On an integer grid, rays exactly through every vertex and every edge midpoint: the
// watertight test hits one of the adjacent triangles, never none, and the grid's cell
// boundaries (which fall on those lines) drop none of them.
TEST(VerticalGrid, RaysThroughVerticesAndEdgesNeverMiss) {
  const TriangleMesh mesh = grid_mesh(17, 17, 1.0, [](int i, int j) { return 0.25 * ((i * 7 + j * 3) % 5); });
  for (const double factor : {0.5, 1.0, 3.0}) {
    const VerticalGrid grid(mesh, factor);
    for (int j = 0; j <= 32; ++j) {
      for (int i = 0; i <= 32; ++i) {
        const Ray ray = vertical(0.5 * i, 0.5 * j, 10.0, -1.0);
        const auto expected = first_hit_brute_force(mesh, ray);
        ASSERT_TRUE(expected.has_value()) << i << ", " << j;
        expect_same(grid.first_hit(ray), expected, std::to_string(i) + ", " + std::to_string(j));
      }
    }
  }
}

TEST(VerticalGrid, ClosedCubeTopFromAboveBottomFromBelow) {
  const TriangleMesh mesh = cube_mesh(-1.0, 1.0);
  const VerticalGrid grid(mesh);
  const auto down = grid.first_hit(vertical(0.3, -0.2, 5.0, -1.0));
  ASSERT_TRUE(down.has_value());
  EXPECT_DOUBLE_EQ(down->point.z(), 1.0);
  EXPECT_DOUBLE_EQ(down->t, 4.0);
  const auto up = grid.first_hit(vertical(0.3, -0.2, -5.0, 2.0));
  ASSERT_TRUE(up.has_value());
  EXPECT_DOUBLE_EQ(up->point.z(), -1.0);
  EXPECT_DOUBLE_EQ(up->t, 2.0);  // t in units of the direction's length
  EXPECT_FALSE(grid.first_hit(vertical(1.5, 0.0, 5.0, -1.0)).has_value());
  Ray short_ray = vertical(0.0, 0.0, 5.0, -1.0);
  short_ray.t_max = 3.9;  // stops above the top
  EXPECT_FALSE(grid.first_hit(short_ray).has_value());
}

// Georeferenced coordinates (UTM-like offsets): cell arithmetic stays exact enough that
// the grid agrees with the reference bit for bit.
TEST(VerticalGrid, MatchesBruteForceFarFromTheOrigin) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> h(-0.5, 0.5);
  TriangleMesh mesh = grid_mesh(21, 21, 0.5, [&](int, int) { return h(rng); });
  for (Vec3& p : mesh.vertices) p += Vec3(512345.0, 6123456.0, -40.0);
  const VerticalGrid grid(mesh);
  EXPECT_GT(check_random_rays(mesh, grid, 10000, 9), 5000);
}

TEST(VerticalGrid, RejectsBadInput) {
  TriangleMesh mesh = cube_mesh(0.0, 1.0);
  const VerticalGrid grid(mesh);
  Ray slanted = vertical(0.5, 0.5, 2.0, -1.0);
  slanted.direction.x() = 0.1;
  EXPECT_THROW(grid.first_hit(slanted), InputError);
  EXPECT_FALSE(grid.first_hit(vertical(NAN, 0.5, 2.0, -1.0)).has_value());
  EXPECT_FALSE(grid.first_hit(vertical(0.5, 0.5, 2.0, 0.0)).has_value());  // zero direction
  mesh.faces.push_back({0, 1, 99});
  EXPECT_THROW(VerticalGrid{mesh}, InputError);
  EXPECT_EQ(VerticalGrid(TriangleMesh{}).first_hit(vertical(0, 0, 1, -1)), std::nullopt);
}

}  // namespace
}  // namespace aimpath::raycast
