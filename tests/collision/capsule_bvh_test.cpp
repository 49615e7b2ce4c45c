// The surface's own tree against brute force: the segment–triangle distance against a dense
// sampling of both, and the tree's capsule distance against a scan of every triangle.
#include "capsule_bvh.hpp"

#include <gtest/gtest.h>

#include <random>

#include "aimpath/core/error.hpp"
#include "aimpath/core/geometry.hpp"

namespace aimpath::collision::detail {
namespace {

TEST(CapsuleBvh, SegmentTriangleDistanceMatchesADenseSampling) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto v = [&] { return Vec3(u(rng), u(rng), u(rng)); };
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 a = v(), b = v(), c = v(), p = v() * 1.5, q = v() * 1.5;
    const double d = segment_triangle(p, q, a, b, c);
    // Sampled: points of the segment against the exact closest point of the triangle, and
    // points of the triangle against the segment; the minimum is an upper bound within the
    // sampling's step of the true distance.
    double sampled = 1e300;
    for (int i = 0; i <= 400; ++i) {
      const Vec3 x = p + (q - p) * (i / 400.0);
      sampled = std::min(sampled, (x - closest_point_on_triangle(x, a, b, c)).norm());
    }
    EXPECT_LE(d, sampled + 1e-12) << trial;
    const double step = (q - p).norm() / 400.0;
    EXPECT_GE(d, sampled - step) << trial;
  }
  // Crossing: 0; parallel above: the height.
  EXPECT_EQ(segment_triangle(Vec3(0.2, 0.2, -1), Vec3(0.2, 0.2, 1), Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)), 0.0);
  EXPECT_NEAR(segment_triangle(Vec3(-1, 0.2, 0.3), Vec3(2, 0.2, 0.3), Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)),
              0.3, 1e-15);
}

TEST(CapsuleBvh, TreeEqualsAScanOfEveryTriangle) {
  // A rough 60 × 60 grid surface (7200 triangles) and random capsules above and through it.
  TriangleMesh mesh;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> noise(-0.05, 0.05), u(-1.0, 1.0);
  const int n = 60;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) mesh.vertices.emplace_back(i / 30.0 - 1.0, j / 30.0 - 1.0, noise(rng));
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const auto a = static_cast<std::uint32_t>(j * n + i), nn = static_cast<std::uint32_t>(n);
      mesh.faces.push_back(Face{a, a + 1, a + nn + 1});
      mesh.faces.push_back(Face{a, a + nn + 1, a + nn});
    }
  const CapsuleBvh bvh(mesh);
  EXPECT_EQ(bvh.triangles(), mesh.faces.size());
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 p(u(rng), u(rng), 0.3 * u(rng) + 0.1), q = p + 0.4 * Vec3(u(rng), u(rng), u(rng));
    const double r = 0.02;
    double brute = 1e300;
    for (const Face& f : mesh.faces)
      brute = std::min(brute, segment_triangle(p, q, mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]));
    EXPECT_EQ(bvh.distance(p, q, r), std::max(0.0, brute - r)) << trial;
    // A cap below the answer returns the cap.
    if (brute - r > 0.05) {
      EXPECT_EQ(bvh.distance(p, q, r, 0.05), 0.05) << trial;
    }
  }
  EXPECT_THROW(CapsuleBvh(TriangleMesh{}), InputError);
}

}  // namespace
}  // namespace aimpath::collision::detail
