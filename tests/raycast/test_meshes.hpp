// Small meshes with known geometry for the raycast tests.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::raycast::testing {

// The BVH, the vertical grid and the reference run the same double arithmetic and break
// ties at equal t by the lowest triangle index, so they must agree exactly — no tolerance.
inline void expect_same(const std::optional<Hit>& a, const std::optional<Hit>& b, const std::string& where) {
  ASSERT_EQ(a.has_value(), b.has_value()) << where;
  if (!a) return;
  EXPECT_EQ(a->triangle, b->triangle) << where;
  EXPECT_EQ(a->t, b->t) << where;
  EXPECT_EQ(a->u, b->u) << where;
  EXPECT_EQ(a->v, b->v) << where;
  EXPECT_EQ(a->point, b->point) << where;
}

/// Heightfield over an nx × ny grid of vertices at (i·spacing, j·spacing, height(i, j)),
/// two triangles per cell (split along the diagonal (i,j)–(i+1,j+1)), counter-clockwise
/// seen from above.
inline TriangleMesh grid_mesh(int nx, int ny, double spacing,
                              const std::function<double(int, int)>& height) {
  TriangleMesh mesh;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) mesh.vertices.emplace_back(i * spacing, j * spacing, height(i, j));
  auto id = [nx](int i, int j) { return static_cast<std::uint32_t>(j * nx + i); };
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      mesh.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return mesh;
}

/// n triangles with vertices uniform in [0, size]^3 near a random centre, edges up to
/// max_edge: overlapping, intersecting, any orientation.
inline TriangleMesh random_soup(int n, double size, double max_edge, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, size);
  std::uniform_real_distribution<double> off(-max_edge, max_edge);
  TriangleMesh mesh;
  for (int k = 0; k < n; ++k) {
    const Vec3 c(pos(rng), pos(rng), pos(rng));
    for (int v = 0; v < 3; ++v) mesh.vertices.push_back(c + Vec3(off(rng), off(rng), off(rng)));
    const auto b = static_cast<std::uint32_t>(3 * k);
    mesh.faces.push_back({b, b + 1, b + 2});
  }
  return mesh;
}

/// The closed axis-aligned cube [lo, hi]^3, 12 triangles wound outwards.
inline TriangleMesh cube_mesh(double lo, double hi) {
  TriangleMesh mesh;
  for (int k = 0; k < 8; ++k)
    mesh.vertices.emplace_back((k & 1) ? hi : lo, (k & 2) ? hi : lo, (k & 4) ? hi : lo);
  mesh.faces = {{0, 2, 1}, {1, 2, 3},   // z = lo
                {4, 5, 6}, {5, 7, 6},   // z = hi
                {0, 1, 4}, {1, 5, 4},   // y = lo
                {2, 6, 3}, {3, 6, 7},   // y = hi
                {0, 4, 2}, {2, 4, 6},   // x = lo
                {1, 3, 5}, {3, 7, 5}};  // x = hi
  return mesh;
}

}  // namespace aimpath::raycast::testing
