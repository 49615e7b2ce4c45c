#include "aimpath/raycast/vertical_grid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/core/huge_pages.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {
namespace {

// Keeps the grid at most this many cells per usable triangle (memory bound).
constexpr double kMaxCellsPerTriangle = 4.0;

// detail::intersect for a vertical ray (kz = 2, and sx = sy = ±0, so the shear adds at
// most the sign of a zero: the decisions and the hit are equal to detail::intersect's).
template <int kX>
bool intersect_vertical(const detail::PreparedRay& r, const double* p0, const double* p1, const double* p2,
                        double t_max, detail::Candidate* out) {
  constexpr int kY = 1 - kX;
  const double a_z = p0[2] - r.org[2];
  const double b_z = p1[2] - r.org[2];
  const double c_z = p2[2] - r.org[2];
  const double ax = p0[kX] - r.org[kX], ay = p0[kY] - r.org[kY];
  const double bx = p1[kX] - r.org[kX], by = p1[kY] - r.org[kY];
  const double cx = p2[kX] - r.org[kX], cy = p2[kY] - r.org[kY];
  double u = cx * by - cy * bx;
  double v = ax * cy - ay * cx;
  double w = bx * ay - by * ax;
  if (u == 0.0) u = detail::exact_sign_difference(cx, by, cy, bx);
  if (v == 0.0) v = detail::exact_sign_difference(ax, cy, ay, cx);
  if (w == 0.0) w = detail::exact_sign_difference(bx, ay, by, ax);
  if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return false;
  const double det = u + v + w;
  if (det == 0.0) return false;
  const double t = (u * (r.sz * a_z) + v * (r.sz * b_z) + w * (r.sz * c_z)) / det;
  if (!(t >= r.t_min && t <= t_max)) return false;
  out->t = t;
  out->u = v / det;
  out->v = w / det;
  return true;
}

}  // namespace

std::size_t VerticalGrid::cell_of(double v, double origin, std::size_t n) const {
  // Monotonic in v (rounding is monotonic): a point inside a triangle's (x, y) box maps
  // into the box's cell range, including points exactly on the box's edges.
  const double c = std::floor((v - origin) * inv_cell_);
  if (!(c > 0.0)) return 0;  // also NaN
  return std::min(static_cast<std::size_t>(c), n - 1);
}

VerticalGrid::VerticalGrid(const TriangleMesh& mesh, double cell_factor) {
  if (!(cell_factor > 0.0) || !std::isfinite(cell_factor))
    throw InputError("vertical grid: cell_factor must be finite and > 0");
  // The arrays are large and written once: huge pages (core/huge_pages.hpp).
  reserve_huge(vertices_, mesh.vertices.size());
  reserve_huge(faces_, mesh.faces.size());
  vertices_.assign(mesh.vertices.begin(), mesh.vertices.end());
  faces_.assign(mesh.faces.begin(), mesh.faces.end());
  const std::size_t num_vertices = vertices_.size();
  std::vector<std::uint32_t> usable;
  reserve_huge(usable, faces_.size());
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
  x1_ = x0_ + static_cast<double>(nx_) * (1.0 / inv_cell_);
  y1_ = y0_ + static_cast<double>(ny_) * (1.0 / inv_cell_);

  // A triangle is listed in the cells its (x, y) projection meets, not in every cell of its
  // box: on a heightfield that halves the lists. Each cell is widened by a margin far above
  // the rounding of cell_of and of the watertight test, so a ray whose (x, y) the test puts
  // inside the triangle (or on its edge) always finds it in its cell.
  double max_abs = 0.0;
  for (const double v : {box.min().x(), box.min().y(), box.max().x(), box.max().y()}) max_abs = std::max(max_abs, std::abs(v));
  const double margin = 1e-6 * cell + 64.0 * std::numeric_limits<double>::epsilon() * max_abs;
  const auto for_each_cell = [&](std::uint32_t f, auto&& visit) {
    const Face& face = faces_[f];
    const Vec3 &a = vertices_[face[0]], &b = vertices_[face[1]], &c = vertices_[face[2]];
    const std::size_t x_lo = cell_of(std::min({a.x(), b.x(), c.x()}), x0_, nx_);
    const std::size_t x_hi = cell_of(std::max({a.x(), b.x(), c.x()}), x0_, nx_);
    const std::size_t y_lo = cell_of(std::min({a.y(), b.y(), c.y()}), y0_, ny_);
    const std::size_t y_hi = cell_of(std::max({a.y(), b.y(), c.y()}), y0_, ny_);
    if (x_lo == x_hi && y_lo == y_hi) {
      visit(y_lo * nx_ + x_lo);
      return;
    }
    // Edge functions of the projection, positive inside (none when it has no area: then
    // every cell of the box is kept, which is only conservative).
    const double area2 = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    const double side = area2 > 0.0 ? 1.0 : area2 < 0.0 ? -1.0 : 0.0;
    const Vec3* corner[3] = {&a, &b, &c};
    double ex[3], ey[3];  // inward normal of edge k (from corner k to k + 1), times its length
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = *corner[k];
      const Vec3& q = *corner[(k + 1) % 3];
      ex[k] = -side * (q.y() - p.y());
      ey[k] = side * (q.x() - p.x());
    }
    for (std::size_t j = y_lo; j <= y_hi; ++j) {
      const double cy_lo = y0_ + static_cast<double>(j) * cell - margin, cy_hi = cy_lo + cell + 2.0 * margin;
      for (std::size_t i = x_lo; i <= x_hi; ++i) {
        const double cx_lo = x0_ + static_cast<double>(i) * cell - margin, cx_hi = cx_lo + cell + 2.0 * margin;
        bool outside = false;
        for (int k = 0; k < 3 && !outside; ++k) {
          // The cell's corner farthest along the edge's inward normal: if even it is
          // outside the edge, the whole cell is.
          const double px = ex[k] >= 0.0 ? cx_hi : cx_lo;
          const double py = ey[k] >= 0.0 ? cy_hi : cy_lo;
          outside = ex[k] * (px - corner[k]->x()) + ey[k] * (py - corner[k]->y()) < 0.0;
        }
        if (!outside) visit(j * nx_ + i);
      }
    }
  };
  // Two passes (count, fill) into CSR arrays; faces in ascending order within a cell.
  std::vector<std::uint32_t> count;
  reserve_huge(count, nx_ * ny_ + 1);
  count.assign(nx_ * ny_ + 1, 0);
  for (const std::uint32_t f : usable) for_each_cell(f, [&](std::size_t c) { ++count[c + 1]; });
  for (std::size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
  reserve_huge(cell_start_, count.size());
  cell_start_.assign(count.begin(), count.end());
  reserve_huge(cell_triangles_, cell_start_.back());
  cell_triangles_.resize(cell_start_.back());
  for (const std::uint32_t f : usable) for_each_cell(f, [&](std::size_t c) { cell_triangles_[count[c]++] = f; });
}

std::optional<Hit> VerticalGrid::first_hit(const Ray& ray) const {
  if (ray.direction.x() != 0.0 || ray.direction.y() != 0.0)
    throw InputError("vertical grid: the ray's direction must be vertical, (0, 0, ±k)");
  detail::PreparedRay r;
  if (!detail::prepare_ray(ray, &r) || nx_ == 0) return std::nullopt;
  const double x = ray.origin.x(), y = ray.origin.y();
  // Outside the grid's box no triangle can contain (x, y).
  if (x < x0_ || y < y0_ || x > x1_ || y > y1_) return std::nullopt;
  const std::size_t c = cell_of(y, y0_, ny_) * nx_ + cell_of(x, x0_, nx_);
  return r.kx == 0 ? nearest_in_cell<0>(ray, r, c) : nearest_in_cell<1>(ray, r, c);
}

template <int kX>
std::optional<Hit> VerticalGrid::nearest_in_cell(const Ray& ray, const detail::PreparedRay& r, std::size_t c) const {
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  double best_t = r.t_max;
  std::uint32_t best_id = kNone;
  detail::Candidate best{};
  for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    const std::uint32_t f = cell_triangles_[k];
    const Face& face = faces_[f];
    detail::Candidate hit;
    if (intersect_vertical<kX>(r, vertices_[face[0]].data(), vertices_[face[1]].data(), vertices_[face[2]].data(),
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
