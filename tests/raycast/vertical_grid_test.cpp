// The vertical grid against the brute-force reference: heightfields (with rays exactly
// through vertices and edges), overlapping soups (several surfaces over one point), a
// closed cube seen from above and below, georeferenced coordinates, and bad input.
#include <cmath>
#include <limits>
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

// A triangle is listed only in the cells its (x, y) projection meets: rays a few ulps
// either side of its edges, and through its corners, still find it wherever the cell
// boundaries fall (several cell sizes, near and far from the origin), as the reference does.
TEST(VerticalGrid, RaysGrazingEdgesFindTheirTriangle) {
  for (const Vec3& offset : {Vec3(0.0, 0.0, 0.0), Vec3(512345.0, 6123456.0, -40.0)}) {
    const TriangleMesh base = random_soup(400, 10.0, 1.5, 21);
    TriangleMesh mesh = base;
    for (Vec3& p : mesh.vertices) p += offset;
    for (const double factor : {0.3, 0.5, 1.0}) {
      SCOPED_TRACE("factor " + std::to_string(factor) + (offset.isZero() ? "" : ", georeferenced"));
      const VerticalGrid grid(mesh, factor);
      std::mt19937 rng(4);
      std::uniform_real_distribution<double> along(0.0, 1.0);
      int hits = 0;
      for (std::size_t f = 0; f < mesh.faces.size(); f += 3) {
        for (int e = 0; e < 3; ++e) {
          const Vec3& a = mesh.vertices[mesh.faces[f][e]];
          const Vec3& b = mesh.vertices[mesh.faces[f][(e + 1) % 3]];
          const Vec3 on_edge = a + along(rng) * (b - a);
          for (const double ulps : {-4.0, 0.0, 4.0}) {
            for (const Vec3& p : {on_edge, a}) {
              const double x = p.x() + ulps * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(p.x()));
              const Ray ray = vertical(x, p.y(), 100.0 + offset.z(), -1.0);
              const auto expected = first_hit_brute_force(mesh, ray);
              expect_same(grid.first_hit(ray), expected, "face " + std::to_string(f));
              if (::testing::Test::HasFailure()) return;
              hits += expected.has_value();
            }
          }
        }
      }
      EXPECT_GT(hits, 1000);
    }
  }
}

// A long thin diagonal triangle is listed in the band of cells it crosses, not in every
// cell of its box. 400 small triangles (0.1 m, below the band) set ~0.25 m cells: a 41 x 41
// grid over the 10 m box. Each small one meets at most 2 x 2 cells; the thin one about 3 per
// row, where its box would be all 1681.
TEST(VerticalGrid, ThinDiagonalTriangleIsListedAlongItsLength) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(10, 10, 0), Vec3(10, 9.9, 0)};
  mesh.faces = {{0, 1, 2}};
  for (int k = 0; k < 400; ++k) {
    const double x = 2.0 + 0.4 * (k % 20), y = 0.02 * (k / 20);
    const auto v = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), {Vec3(x, y, 0), Vec3(x + 0.1, y, 0), Vec3(x, y + 0.1, 0)});
    mesh.faces.push_back({v, v + 1, v + 2});
  }
  const VerticalGrid grid(mesh);
  ASSERT_GE(grid.num_cells(), 30u * 30u);
  EXPECT_LT(grid.num_references(), 4u * 400u + 4u * 41u);
  for (int k = 1; k < 100; ++k) {
    const double s = 0.01 * k;
    const Ray ray = vertical(10.0 * s, 9.95 * s, 1.0, -1.0);
    const auto expected = first_hit_brute_force(mesh, ray);
    ASSERT_TRUE(expected.has_value()) << k;
    expect_same(grid.first_hit(ray), expected, std::to_string(k));
  }
}

// The grid prepares vertical rays on its own (the exponent from the bits, powers of two by
// multiplication): any length of direction, including the extremes it hands back to the
// general code (|e| > 900), and t ranges that cut the hit, give the reference's hits.
TEST(VerticalGrid, DirectionLengthsAndTRangesMatchTheReference) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> h(-0.3, 0.3);
  const TriangleMesh mesh = grid_mesh(9, 9, 0.5, [&](int, int) { return h(rng); });
  const VerticalGrid grid(mesh);
  std::uniform_real_distribution<double> at(0.0, 4.0);
  for (const double length : {1e-300, 1e-280, 1e-200, 3e-5, 0.7, 1.0, 2.0, 3.7, 1e5, 1e200, 1e300}) {
    for (const double sign : {-1.0, 1.0}) {
      for (int k = 0; k < 50; ++k) {
        Ray ray = vertical(at(rng), at(rng), sign < 0 ? 5.0 : -5.0, sign * length);
        if (k % 3 == 1) ray.t_max = 4.9 / length;  // the hit is ~5 m away: sometimes cut
        if (k % 3 == 2) ray.t_min = 5.05 / length;
        expect_same(grid.first_hit(ray), first_hit_brute_force(mesh, ray), "length " + std::to_string(length));
        if (::testing::Test::HasFailure()) return;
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
