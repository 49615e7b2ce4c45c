// The inputs of each side-by-side task, built from bench/common/inputs.hpp, and the measures
// every implementation reports the same way (coverage of a mesh, accuracy of a plane).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "../common/inputs.hpp"
#include "harness.hpp"

namespace aimpath::bench {

/// The three ray sets of the ray-casting task, rays_side² rays each.
struct RaySet {
  std::string task;  // "rays_camera", "rays_raster", "rays_random"
  std::vector<raycast::Ray> rays;
};

inline std::vector<RaySet> ray_sets(int rays_side) {
  std::vector<RaySet> sets;
  sets.push_back({"rays_camera", camera_rays(rays_side)});
  sets.push_back({"rays_raster", lawnmower_rays(rays_side)});
  sets.push_back({"rays_random", random_rays(static_cast<std::size_t>(rays_side) * rays_side)});
  return sets;
}

/// Every stride-th ray (for the slow implementations; the throughput stays comparable).
inline std::vector<raycast::Ray> strided(const std::vector<raycast::Ray>& rays, std::size_t stride) {
  std::vector<raycast::Ray> out;
  for (std::size_t i = 0; i < rays.size(); i += stride) out.push_back(rays[i]);
  return out;
}

/// Total area (m²) of the triangles (a, b, c) produced by tri(i) for i < count.
template <class Tri>
double total_area(std::size_t count, Tri tri) {
  double area = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    const std::array<Vec3, 3> t = tri(i);
    area += 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm();
  }
  return area;
}

/// Area (m²) of the meshing seabed over the square the jittered grid of unorganized(n)
/// spans, [0, (side − 1) h]²: what a mesh of full coverage covers (numerically, 400² cells).
inline double reference_area(std::size_t n) {
  const auto side = static_cast<std::size_t>(std::sqrt(static_cast<double>(n)));
  const double extent = 10.0 / side * (side - 1);
  constexpr int kCells = 400;
  const double h = extent / kCells;
  double area = 0.0;
  for (int j = 0; j < kCells; ++j)
    for (int i = 0; i < kCells; ++i) {
      auto p = [&](int a, int b) { return Vec3(a * h, b * h, mesh_seabed_z(a * h, b * h)); };
      const Vec3 p00 = p(i, j), p10 = p(i + 1, j), p11 = p(i + 1, j + 1), p01 = p(i, j + 1);
      area += 0.5 * (p10 - p00).cross(p11 - p00).norm() + 0.5 * (p11 - p00).cross(p01 - p00).norm();
    }
  return area;
}

/// Adds the mesh-coverage fields of a meshing record.
inline void coverage(Record& r, std::size_t points, std::size_t faces, double area) {
  r.num("points", static_cast<double>(points));
  r.num("faces", static_cast<double>(faces));
  r.num("area_m2", area);
  r.num("coverage", area / reference_area(points));
}

/// Adds the accuracy of a fitted plane n·p = d (n any length, any sign) against bottom()'s
/// true plane: normal angle (deg) and offset error (m, along the true normal, at the
/// patch's centre).
inline void plane_accuracy(Record& r, Vec3 n, double d) {
  const double len = n.norm();
  n /= len;
  d /= len;
  if (n.dot(bottom_normal()) < 0.0) {
    n = -n;
    d = -d;
  }
  const double angle = std::acos(std::min(1.0, n.dot(bottom_normal()))) * 180.0 / M_PI;
  // Where the fitted plane crosses the true normal line through the patch centre 2 m·m.
  const Vec3 c = kBottomOffset * bottom_normal();
  const double offset = (d - n.dot(c)) / n.dot(bottom_normal());
  r.num("angle_deg", angle);
  r.num("offset_err_m", std::abs(offset));
}

}  // namespace aimpath::bench
