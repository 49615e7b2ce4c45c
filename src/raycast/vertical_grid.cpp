#include "aimpath/raycast/vertical_grid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "aimpath/core/error.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {
namespace {

// Keeps the grid at most this many cells per usable triangle (memory bound).
constexpr double kMaxCellsPerTriangle = 4.0;

}  // namespace

std::size_t VerticalGrid::cell_of(double v, double origin, std::size_t n) const {
  // Monotonic in v (rounding is monotonic): a point inside a triangle's (x, y) box maps
  // into the box's cell range, including points exactly on the box's edges.
  const double c = std::floor((v - origin) * inv_cell_);
  if (!(c > 0.0)) return 0;  // also NaN
  return std::min(static_cast<std::size_t>(c), n - 1);
}

VerticalGrid::VerticalGrid(const TriangleMesh& mesh, double cell_factor)
    : vertices_(mesh.vertices), faces_(mesh.faces) {
  if (!(cell_factor > 0.0) || !std::isfinite(cell_factor))
    throw InputError("vertical grid: cell_factor must be finite and > 0");
  const std::size_t num_vertices = vertices_.size();
  std::vector<std::uint32_t> usable;
  usable.reserve(faces_.size());
  Eigen::AlignedBox2d box;
  double extent_sum = 0.0;
  for (std::size_t f = 0; f < faces_.size(); ++f) {
    const Face& face = faces_[f];
    for (int k = 0; k < 3; ++k)
      if (face[k] >= num_vertices)
        throw InputError("mesh: face " + std::to_string(f) + ": vertex index " + std::to_string(face[k]) +
                         " >= " + std::to_string(num_vertices) + " vertices");
    const Vec3 &a = vertices_[face[0]], &b = vertices_[face[1]], &c = vertices_[face[2]];
    if (!detail::triangle_usable(a.data(), b.data(), c.data())) continue;
    usable.push_back(static_cast<std::uint32_t>(f));
    Eigen::AlignedBox2d tri;
    for (const Vec3* p : {&a, &b, &c}) tri.extend(p->head<2>());
    box.extend(tri);
    extent_sum += tri.sizes().maxCoeff();
  }
  if (usable.empty()) return;  // nx_ = ny_ = 0: every ray misses

  const Eigen::Vector2d size = box.sizes();
  double cell = cell_factor * extent_sum / static_cast<double>(usable.size());
  const double min_cell = std::sqrt(std::max(size.x() * size.y(), 0.0) /
                                    (kMaxCellsPerTriangle * static_cast<double>(usable.size())));
  cell = std::max({cell, min_cell, 1e-9 * std::max(1.0, size.maxCoeff())});
  x0_ = box.min().x();
  y0_ = box.min().y();
  inv_cell_ = 1.0 / cell;
  const auto cells_along = [&](double extent) {
    const double n = std::floor(extent * inv_cell_) + 1.0;
    return static_cast<std::size_t>(std::clamp(n, 1.0, 1e6));
  };
  nx_ = cells_along(size.x());
  ny_ = cells_along(size.y());

  // Two passes (count, fill) into CSR arrays; faces in ascending order within a cell.
  const auto cell_range = [&](std::uint32_t f) {
    const Face& face = faces_[f];
    double lo_x = vertices_[face[0]].x(), hi_x = lo_x, lo_y = vertices_[face[0]].y(), hi_y = lo_y;
    for (int k = 1; k < 3; ++k) {
      lo_x = std::min(lo_x, vertices_[face[k]].x());
      hi_x = std::max(hi_x, vertices_[face[k]].x());
      lo_y = std::min(lo_y, vertices_[face[k]].y());
      hi_y = std::max(hi_y, vertices_[face[k]].y());
    }
    return std::array<std::size_t, 4>{cell_of(lo_x, x0_, nx_), cell_of(hi_x, x0_, nx_),
                                      cell_of(lo_y, y0_, ny_), cell_of(hi_y, y0_, ny_)};
  };
  std::vector<std::uint32_t> count(nx_ * ny_ + 1, 0);
  for (const std::uint32_t f : usable) {
    const auto [x_lo, x_hi, y_lo, y_hi] = cell_range(f);
    for (std::size_t j = y_lo; j <= y_hi; ++j)
      for (std::size_t i = x_lo; i <= x_hi; ++i) ++count[j * nx_ + i + 1];
  }
  for (std::size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
  cell_start_ = count;
  cell_triangles_.resize(cell_start_.back());
  for (const std::uint32_t f : usable) {
    const auto [x_lo, x_hi, y_lo, y_hi] = cell_range(f);
    for (std::size_t j = y_lo; j <= y_hi; ++j)
      for (std::size_t i = x_lo; i <= x_hi; ++i) cell_triangles_[count[j * nx_ + i]++] = f;
  }
}

std::optional<Hit> VerticalGrid::first_hit(const Ray& ray) const {
  if (ray.direction.x() != 0.0 || ray.direction.y() != 0.0)
    throw InputError("vertical grid: the ray's direction must be vertical, (0, 0, ±k)");
  detail::PreparedRay r;
  if (!detail::prepare_ray(ray, &r) || nx_ == 0) return std::nullopt;
  const double x = ray.origin.x(), y = ray.origin.y();
  // Outside the grid's box no triangle can contain (x, y).
  const double cell = 1.0 / inv_cell_;
  if (x < x0_ || y < y0_ || x > x0_ + static_cast<double>(nx_) * cell ||
      y > y0_ + static_cast<double>(ny_) * cell)
    return std::nullopt;
  const std::size_t c = cell_of(y, y0_, ny_) * nx_ + cell_of(x, x0_, nx_);
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  double best_t = r.t_max;
  std::uint32_t best_id = kNone;
  detail::Candidate best{};
  for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    const std::uint32_t f = cell_triangles_[k];
    const Face& face = faces_[f];
    detail::Candidate hit;
    if (detail::intersect(r, vertices_[face[0]].data(), vertices_[face[1]].data(), vertices_[face[2]].data(),
                          best_t, &hit) &&
        detail::nearer(hit.t, f, best_t, best_id)) {
      best = hit;
      best_t = hit.t;
      best_id = f;
    }
  }
  if (best_id == kNone) return std::nullopt;
  return detail::make_hit(ray, r, best, best_id);
}

std::size_t VerticalGrid::memory_bytes() const {
  return vertices_.capacity() * sizeof(Vec3) + faces_.capacity() * sizeof(Face) +
         cell_start_.capacity() * sizeof(std::uint32_t) + cell_triangles_.capacity() * sizeof(std::uint32_t);
}

}  // namespace aimpath::raycast
