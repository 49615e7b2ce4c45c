// Private: the local sampling spacing at each point of a 2.5D cloud's projection (the
// Delaunay mesher's default edge rule, delaunay_mesher.hpp), by counting points in a
// grid of cells around it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "aimpath/core/huge_pages.hpp"
#include "delaunay2d.hpp"

namespace aimpath::surface::detail {

/// Neighbours a spacing estimate counts at least (where the cloud has them).
inline constexpr std::size_t kSpacingNeighbours = 8;

/// The Delaunay mesher's rise limit never falls below this × the median rise of the
/// edges along the view: the scan's noise floor. With Gaussian height noise σ the rise of
/// an edge is ~N(0, 2σ²), its median 0.95 σ, so 9 medians are 6 standard deviations of
/// a rise: noise alone is not cut (one edge in 5·10^8) however it compares to the spacing,
/// while an outlier's spike far above the noise is.
inline constexpr double kRiseOverMedian = 9.0;

/// For each of the n points xy (finite, n >= 1): the local spacing, the side of the square
/// each point has to itself around it, 1 / sqrt(local density). The density is counted in
/// a grid of square cells over the points' bounding box, one cell per point on average:
/// around the point's cell, the smallest block of (2r + 1)² cells (r >= 1, cut to the
/// grid) holding at least kSpacingNeighbours other points, or the whole grid; spacing =
/// sqrt(block area / other points in it). A block half over a gap (a point on a hole's
/// rim) reads up to √2 times the spacing inside; the bounding box's own edge is no gap (the
/// block is cut there). Counts are a summed-area table: O(1) per block, O(n) in all for
/// a cloud of even density (r grows by r / 4 + 1 a step, so a lone point far from the
/// rest costs O(log) steps beyond the first few).
inline std::vector<double> grid_spacing(const Point2* xy, std::size_t n) {
  std::vector<double> spacing;
  reserve_huge(spacing, n);
  spacing.assign(n, 0.0);
  if (n == 0) return spacing;
  double x_min = xy[0].x, x_max = xy[0].x, y_min = xy[0].y, y_max = xy[0].y;
  for (std::size_t i = 1; i < n; ++i) {
    x_min = std::min(x_min, xy[i].x), x_max = std::max(x_max, xy[i].x);
    y_min = std::min(y_min, xy[i].y), y_max = std::max(y_max, xy[i].y);
  }
  const double width = x_max - x_min, height = y_max - y_min;
  // One cell per point over the box; a box thin in one direction gets one row of cells.
  double cell = std::sqrt(width * height / static_cast<double>(n));
  if (!(cell > 0.0)) cell = std::max(width, height) / static_cast<double>(n);
  if (!(cell > 0.0)) return spacing;  // all points at one place
  const auto cells_along = [&](double extent) {
    return static_cast<std::size_t>(std::clamp(std::floor(extent / cell) + 1.0, 1.0, static_cast<double>(n)));
  };
  const std::size_t gx = cells_along(width), gy = cells_along(height);
  auto cell_of = [&](const Point2& p) {
    const auto i = std::min(gx - 1, static_cast<std::size_t>((p.x - x_min) / cell));
    const auto j = std::min(gy - 1, static_cast<std::size_t>((p.y - y_min) / cell));
    return std::pair(i, j);
  };
  // sat[(j)(gx + 1) + i]: points in cells [0, i) × [0, j).
  const std::size_t stride = gx + 1;
  std::vector<std::uint32_t> sat;
  reserve_huge(sat, stride * (gy + 1));
  sat.assign(stride * (gy + 1), 0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto [i, j] = cell_of(xy[k]);
    ++sat[(j + 1) * stride + i + 1];
  }
  for (std::size_t j = 1; j <= gy; ++j) {
    std::uint32_t row = 0;
    for (std::size_t i = 1; i <= gx; ++i) {
      row += sat[j * stride + i];
      sat[j * stride + i] = sat[(j - 1) * stride + i] + row;
    }
  }
  const std::size_t grid_side = std::max(gx, gy);
  for (std::size_t k = 0; k < n; ++k) {
    const auto [i, j] = cell_of(xy[k]);
    for (std::size_t r = 1;; r += r / 4 + 1) {
      const std::size_t i0 = i >= r ? i - r : 0, j0 = j >= r ? j - r : 0;
      const std::size_t i1 = std::min(gx, i + r + 1), j1 = std::min(gy, j + r + 1);
      const std::uint32_t count = sat[j1 * stride + i1] - sat[j0 * stride + i1] - sat[j1 * stride + i0] + sat[j0 * stride + i0];
      const std::size_t others = count - 1;
      if (others >= kSpacingNeighbours || r >= grid_side) {
        const double area = static_cast<double>((i1 - i0) * (j1 - j0)) * cell * cell;
        spacing[k] = std::sqrt(area / static_cast<double>(std::max<std::size_t>(others, 1)));
        break;
      }
    }
  }
  return spacing;
}

}  // namespace aimpath::surface::detail
