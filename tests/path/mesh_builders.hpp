// Analytic test surfaces sampled into meshes: heightfield grids (with optional holes) and
// cylinders (a pipe). Shared by the path stage's tests.
#pragma once

#include <cmath>
#include <functional>
#include <numbers>

#include "aimpath/core/types.hpp"

namespace aimpath::path::testing {

struct GridSpec {
  double x0 = 0.0, x1 = 1.0, y0 = 0.0, y1 = 1.0;
  int nx = 4, ny = 4;  // cells
  // cell (i, j) is left out (a hole) when this returns true
  std::function<bool(int, int)> skip_cell = [](int, int) { return false; };
  bool clockwise = false;  // wind faces clockwise seen from above (to test re-orientation)
};

/// z = height(x, y) on a regular grid; each cell split along its (i, j)–(i+1, j+1) diagonal.
inline TriangleMesh grid_mesh(const GridSpec& g, const std::function<double(double, double)>& height) {
  TriangleMesh mesh;
  const double dx = (g.x1 - g.x0) / g.nx, dy = (g.y1 - g.y0) / g.ny;
  for (int j = 0; j <= g.ny; ++j) {
    for (int i = 0; i <= g.nx; ++i) {
      // exact grid coordinates at the ends, so lines x = x1 are representable
      const double x = i == g.nx ? g.x1 : g.x0 + i * dx;
      const double y = j == g.ny ? g.y1 : g.y0 + j * dy;
      mesh.vertices.emplace_back(x, y, height(x, y));
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (g.nx + 1) + i); };
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      if (g.skip_cell(i, j)) continue;
      Face a{id(i, j), id(i + 1, j), id(i + 1, j + 1)};
      Face b{id(i, j), id(i + 1, j + 1), id(i, j + 1)};
      if (g.clockwise) {
        std::swap(a[1], a[2]);
        std::swap(b[1], b[2]);
      }
      mesh.faces.push_back(a);
      mesh.faces.push_back(b);
    }
  }
  return mesh;
}

struct CylinderSpec {
  double radius = 0.5;
  double x = 0.0, z = 0.5;     // axis along y through (x, ·, z)
  double y0 = -1.5, y1 = 1.5;  // extent along the axis
  int around = 48;             // facets around (a vertex at angle 0: the silhouette)
  int along = 6;
  bool closed = true;  // caps at y0 and y1
  bool inward = false;  // wind faces inward (to test re-orientation)
};

/// A cylinder with its axis along y; vertex k of a ring at angle 2πk/around from +x
/// towards +z.
inline TriangleMesh cylinder_mesh(const CylinderSpec& c) {
  TriangleMesh mesh;
  for (int j = 0; j <= c.along; ++j) {
    const double y = c.y0 + (c.y1 - c.y0) * j / c.along;
    for (int k = 0; k < c.around; ++k) {
      const double t = 2.0 * std::numbers::pi * k / c.around;
      mesh.vertices.emplace_back(c.x + c.radius * std::cos(t), y, c.z + c.radius * std::sin(t));
    }
  }
  auto id = [&](int k, int j) { return static_cast<std::uint32_t>(j * c.around + (k % c.around)); };
  auto add = [&](Face f) {
    if (c.inward) std::swap(f[1], f[2]);
    mesh.faces.push_back(f);
  };
  // outward: angle increases from +x towards +z, y increases; (dθ) × (dy) points outward?
  // tangent_θ = (−sin, 0, cos), tangent_y = (0, 1, 0): t_θ × t_y = (−cos, 0, −sin) (inward),
  // so outward faces run (k, j) → (k, j+1) → (k+1, j).
  for (int j = 0; j < c.along; ++j) {
    for (int k = 0; k < c.around; ++k) {
      add({id(k, j), id(k, j + 1), id(k + 1, j)});
      add({id(k + 1, j), id(k, j + 1), id(k + 1, j + 1)});
    }
  }
  if (c.closed) {
    const auto centre0 = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.emplace_back(c.x, c.y0, c.z);
    const auto centre1 = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.emplace_back(c.x, c.y1, c.z);
    for (int k = 0; k < c.around; ++k) {
      add({centre0, id(k, 0), id(k + 1, 0)});              // faces −y
      add({centre1, id(k + 1, c.along), id(k, c.along)});  // faces +y
    }
  }
  return mesh;
}

/// Concatenates meshes (separate components: no shared vertices).
inline TriangleMesh concatenate(const TriangleMesh& a, const TriangleMesh& b) {
  TriangleMesh out = a;
  const auto offset = static_cast<std::uint32_t>(a.vertices.size());
  out.vertices.insert(out.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (Face f : b.faces) out.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  out.vertex_normals.clear();
  return out;
}

}  // namespace aimpath::path::testing
