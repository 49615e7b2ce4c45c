// Vertical rays over a 2.5D surface (a seabed scan, a template projected along −z, paper
// §5): a uniform grid over (x, y) listing the triangles whose (x, y) projection meets
// each cell. A vertical ray then tests only the triangles of its one cell, where a BVH
// descends ~20 levels. Same watertight test (Eq. 6–12) and tie rule as Bvh and
// first_hit_brute_force, so the hits are bit-identical to theirs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/ray.hpp"

namespace aimpath::raycast {
namespace detail {
struct PreparedRay;
}

class VerticalGrid {
 public:
  /// Builds the grid over mesh (copied: the grid owns its data). Cells are squares of
  /// about cell_factor × the mean (x, y) extent of a triangle; at most ~4 cells per
  /// triangle. A triangle is listed in the cells its (x, y) projection meets (cells
  /// widened by a margin well above rounding), not in all cells of its box: at the default
  /// a heightfield's ray tests ~4 triangles. Non-finite, huge (beyond the ray test's range) and zero-area triangles are
  /// left out, as the BVH leaves them out. Throws InputError for a face index out of range.
  explicit VerticalGrid(const TriangleMesh& mesh, double cell_factor = 0.5);

  /// The nearest hit of a vertical ray (direction (0, 0, ±k), k > 0) in [t_min, t_max],
  /// equal to Bvh::first_hit's. nullopt for a miss or an unusable ray (non-finite, zero
  /// direction). Throws InputError when the direction has a non-zero x or y.
  std::optional<Hit> first_hit(const Ray& ray) const;

  std::size_t num_triangles() const { return faces_.size(); }
  std::size_t num_cells() const { return nx_ * ny_; }
  /// Triangle references over all cells (≥ num_triangles: a triangle may span cells).
  std::size_t num_references() const { return cell_triangles_.size(); }
  std::size_t memory_bytes() const;

 private:
  std::vector<Vec3> vertices_;
  std::vector<Face> faces_;
  double x0_ = 0.0, y0_ = 0.0, inv_cell_ = 1.0;
  double x1_ = 0.0, y1_ = 0.0;  // the far corner of the grid's box
  std::size_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> cell_start_;      // num_cells() + 1 offsets
  std::vector<std::uint32_t> cell_triangles_;  // face indices, ascending within a cell

  // Cell coordinate of x (or y) along an axis of n cells from origin; clamped.
  std::size_t cell_of(double v, double origin, std::size_t n) const;
  // The nearest hit among cell c's triangles (kX: the test's first axis, 0 for an upward ray).
  template <int kX>
  std::optional<Hit> nearest_in_cell(const Ray& ray, const detail::PreparedRay& r, std::size_t c) const;
};

}  // namespace aimpath::raycast
