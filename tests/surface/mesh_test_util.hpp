// Analytic scenes for the meshing tests: a sinusoidal seabed, a pipe on a flat bottom,
// sonar-like organized scans. Seeded generators only.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::surface::test {

/// The seabed of the tests: z = −2 + 0.1·sin(2x)·cos(3y).
inline double seabed_z(double x, double y) { return -2.0 + 0.1 * std::sin(2.0 * x) * std::cos(3.0 * y); }

/// Bound on the spectral norm of the seabed's Hessian: its Frobenius norm is at most
/// sqrt(0.4² + 0.9² + 2·0.6²) = 1.3.
inline constexpr double kSeabedHessianBound = 1.3;

/// Points (x, y, height(x, y)) on a square grid over [lo, hi]² with spacing h, each
/// moved by up to jitter·h in x and y (uniform, seeded): an unorganized cloud.
inline PointCloud jittered_grid(double lo, double hi, double h, double jitter, std::uint32_t seed,
                                const std::function<double(double, double)>& height) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter * h, jitter * h);
  PointCloud cloud;
  const int n = static_cast<int>(std::lround((hi - lo) / h)) + 1;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = lo + i * h + u(rng);
      const double y = lo + j * h + u(rng);
      cloud.points.emplace_back(x, y, height(x, y));
    }
  }
  cloud.width = cloud.points.size();
  cloud.height = 1;
  return cloud;
}

/// A uniformly random sampling (x, y uniform over [x_lo, x_hi] × [y_lo, y_hi], seeded) of
/// the surface z = height(x, y): n points drawn, less those where keep(x, y) is false.
/// Its typical spacing is sqrt(area / n) (1 / sqrt(density)).
inline PointCloud random_field(double x_lo, double x_hi, double y_lo, double y_hi, std::size_t n, std::uint32_t seed,
                               const std::function<double(double, double)>& height,
                               const std::function<bool(double, double)>& keep = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(x_lo, x_hi), uy(y_lo, y_hi);
  PointCloud cloud;
  cloud.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = ux(rng), y = uy(rng);
    if (!keep || keep(x, y)) cloud.points.emplace_back(x, y, height(x, y));
  }
  cloud.width = cloud.points.size();
  cloud.height = 1;
  return cloud;
}

/// A sonar-like organized scan from a sensor at the origin looking down: rows are pings
/// (along-track angle), columns beams (across-track angle), both spanning ±half_angle.
/// Each ray's range comes from range(direction); NaN means no return.
inline PointCloud organized_scan(std::size_t rows, std::size_t cols, double half_angle,
                                 const std::function<double(const Vec3&)>& range) {
  PointCloud cloud;
  cloud.width = cols;
  cloud.height = rows;
  for (std::size_t r = 0; r < rows; ++r) {
    const double along = -half_angle + 2.0 * half_angle * static_cast<double>(r) / static_cast<double>(rows - 1);
    for (std::size_t c = 0; c < cols; ++c) {
      const double across = -half_angle + 2.0 * half_angle * static_cast<double>(c) / static_cast<double>(cols - 1);
      const Vec3 dir = Vec3(std::tan(along), std::tan(across), -1.0).normalized();
      cloud.points.push_back(range(dir) * dir);
    }
  }
  return cloud;
}

/// Range along unit dir from the origin to the plane z = z0 (< 0).
inline double range_to_plane(const Vec3& dir, double z0) { return z0 / dir.z(); }

/// (b − a) × (c − a) of face f: its normal by winding, length twice its area.
inline Vec3 winding_normal(const TriangleMesh& mesh, const Face& f) {
  return (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
}

inline double longest_edge(const TriangleMesh& mesh, const Face& f) {
  double longest = 0.0;
  for (int e = 0; e < 3; ++e) longest = std::max(longest, (mesh.vertices[f[(e + 1) % 3]] - mesh.vertices[f[e]]).norm());
  return longest;
}

}  // namespace aimpath::surface::test
