// The generated inputs shared by the benchmarks (bench/raycast, bench/surface, bench/cloud and
// the side-by-side runs in bench/peers): every generator is seeded, so two programs built
// from this header see bit-identical meshes, rays and clouds.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::bench {

// ---- Ray casting (bench/raycast) ------------------------------------------------------

constexpr double kSeabedSide = 10.0;  // m, the seabed mesh spans [0, 10] × [0, 10]

/// A seabed: an n × n heightfield over 10 m × 10 m around z = −20 m (long swell, ripples
/// and seeded roughness of a few centimetres); 2 (n − 1)² triangles (n = 708: ~1M).
inline TriangleMesh seabed(int n) {
  std::mt19937 rng(42);
  std::normal_distribution<double> rough(0.0, 0.01);
  TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(n) * n);
  const double h = kSeabedSide / (n - 1);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = i * h, y = j * h;
      mesh.vertices.emplace_back(
          x, y, -20.0 + 0.3 * std::sin(0.6 * x) * std::cos(0.4 * y) + 0.05 * std::sin(5.0 * x + 3.0 * y) + rough(rng));
    }
  }
  mesh.faces.reserve(2 * static_cast<std::size_t>(n - 1) * (n - 1));
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * n + i); };
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      mesh.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return mesh;
}

/// Rays from one point 2 m above the seabed's centre, in a 60° cone (a side × side image,
/// row by row): the operator's camera.
inline std::vector<raycast::Ray> camera_rays(int side) {
  std::vector<raycast::Ray> rays;
  rays.reserve(static_cast<std::size_t>(side) * side);
  const double half = std::tan(30.0 * M_PI / 180.0);
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c) {
      raycast::Ray ray;
      ray.origin = Vec3(0.5 * kSeabedSide, 0.5 * kSeabedSide, -18.0);
      ray.direction =
          Vec3(half * (2.0 * (c + 0.5) / side - 1.0), half * (2.0 * (r + 0.5) / side - 1.0), -1.0)
              .normalized();
      rays.push_back(ray);
    }
  return rays;
}

/// The same rays shuffled: no coherence between neighbours.
inline std::vector<raycast::Ray> shuffled(std::vector<raycast::Ray> rays) {
  std::mt19937 rng(7);
  std::shuffle(rays.begin(), rays.end(), rng);
  return rays;
}

/// Straight down from 2 m above, a boustrophedon raster of side × side over the seabed.
inline std::vector<raycast::Ray> lawnmower_rays(int side) {
  std::vector<raycast::Ray> rays;
  rays.reserve(static_cast<std::size_t>(side) * side);
  for (int r = 0; r < side; ++r)
    for (int k = 0; k < side; ++k) {
      const int c = (r % 2 == 0) ? k : side - 1 - k;
      raycast::Ray ray;
      ray.origin = Vec3(kSeabedSide * (c + 0.5) / side, kSeabedSide * (r + 0.5) / side, -18.0);
      ray.direction = Vec3(0.0, 0.0, -1.0);
      rays.push_back(ray);
    }
  return rays;
}

/// count incoherent rays: origins uniform over the seabed's square 2 m above it,
/// directions uniform in the 60° cone around −z (each ray from its own point).
inline std::vector<raycast::Ray> random_rays(std::size_t count) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(0.0, kSeabedSide), unit(0.0, 1.0);
  const double cos_max = std::cos(30.0 * M_PI / 180.0);
  std::vector<raycast::Ray> rays;
  rays.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double cz = 1.0 - unit(rng) * (1.0 - cos_max);  // uniform on the spherical cap
    const double sz = std::sqrt(1.0 - cz * cz), phi = 2.0 * M_PI * unit(rng);
    raycast::Ray ray;
    ray.origin = Vec3(pos(rng), pos(rng), -18.0);
    ray.direction = Vec3(sz * std::cos(phi), sz * std::sin(phi), -cz);
    rays.push_back(ray);
  }
  return rays;
}

// ---- Meshing (bench/surface) ----------------------------------------------------------

/// The meshing benchmarks' seabed: 2 m down, 10 cm swell.
inline double mesh_seabed_z(double x, double y) { return -2.0 + 0.1 * std::sin(2.0 * x) * std::cos(3.0 * y); }

/// n points (floor(sqrt n)² exactly) of the meshing seabed on a jittered square grid over
/// 10 m × 10 m, in random order (no scan coherence).
inline PointCloud unorganized(std::size_t n) {
  std::mt19937 rng(2);
  const auto side = static_cast<std::size_t>(std::sqrt(static_cast<double>(n)));
  const double h = 10.0 / side;
  std::uniform_real_distribution<double> jitter(-0.3 * h, 0.3 * h);
  PointCloud cloud;
  cloud.points.reserve(side * side);
  for (std::size_t j = 0; j < side; ++j) {
    for (std::size_t i = 0; i < side; ++i) {
      const double x = i * h + jitter(rng);
      const double y = j * h + jitter(rng);
      cloud.points.emplace_back(x, y, mesh_seabed_z(x, y));
    }
  }
  std::shuffle(cloud.points.begin(), cloud.points.end(), rng);
  cloud.width = cloud.points.size();
  return cloud;
}

// ---- Plane fit (bench/cloud) ----------------------------------------------------------

/// The true plane of bottom(): unit normal m (pointing from the sensor at the origin to
/// the plane, 20° off −z) and offset d = 2 m (m·p = d), before any georeferencing shift.
inline Vec3 bottom_normal() { return Vec3(std::sin(0.35), 0.0, -std::cos(0.35)); }
constexpr double kBottomOffset = 2.0;                               // m
inline Vec3 bottom_shift() { return Vec3(500000.0, 4000000.0, 0.0); }  // georeferenced clouds

/// A 20°-tilted bottom 2 m below, 10 m × 10 m, sigma 5 mm, 20 % outliers in a 2 m slab;
/// optionally translated by bottom_shift() (georeferenced).
inline PointCloud bottom(std::size_t n, bool georeferenced) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-5.0, 5.0), slab(-1.0, 1.0), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.005);
  const Vec3 m = bottom_normal();
  const Vec3 e1 = m.unitOrthogonal(), e2 = m.cross(e1);
  const Vec3 offset = georeferenced ? bottom_shift() : Vec3::Zero();
  PointCloud c;
  c.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double along = unit(rng) < 0.2 ? slab(rng) : noise(rng);
    c.points.push_back(offset + kBottomOffset * m + u(rng) * e1 + u(rng) * e2 + along * m);
  }
  c.width = n;
  return c;
}

}  // namespace aimpath::bench
