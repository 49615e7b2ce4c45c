// Private: the order of 2D points along a Hilbert curve, for incremental Delaunay
// insertion (each point lands next to the one before, so the walk to locate it is short
// and the triangulation's memory follows the plane).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "aimpath/core/huge_pages.hpp"

namespace aimpath::surface::detail {

/// Index along the Hilbert curve of order 16 (a 2^16 × 2^16 grid) of the cell (x, y),
/// both < 2^16: the classic form (at each level pick the quadrant, then rotate the lower
/// bits into its frame) with the rotation kept as two flags, so that each level is one
/// table lookup and no branch.
inline std::uint32_t hilbert_index(std::uint32_t x, std::uint32_t y) {
  // State bits: 1 = the lower bits are inverted, 2 = x and y are swapped (the two commute).
  // Entry [state][bx][by] = digit | next state << 2.
  static constexpr std::array<std::uint8_t, 16> kNext = [] {
    std::array<std::uint8_t, 16> table{};
    for (unsigned state = 0; state < 4; ++state) {
      for (unsigned bx = 0; bx < 2; ++bx) {
        for (unsigned by = 0; by < 2; ++by) {
          unsigned rx = bx ^ (state & 1u), ry = by ^ (state & 1u);
          if (state & 2u) std::swap(rx, ry);
          unsigned next = state;
          if (ry == 0) next ^= (rx == 1 ? 1u : 0u) | 2u;
          table[state << 2 | bx << 1 | by] = static_cast<std::uint8_t>(((3u * rx) ^ ry) | next << 2);
        }
      }
    }
    return table;
  }();
  std::uint32_t d = 0;
  std::uint32_t state = 0;
  for (int level = 15; level >= 0; --level) {
    const std::uint32_t entry = kNext[state << 2 | ((x >> level) & 1u) << 1 | ((y >> level) & 1u)];
    d = d << 2 | (entry & 3u);
    state = entry >> 2;
  }
  return d;
}

/// Below this many points hilbert_order sorts by comparison, above by radix.
inline constexpr std::size_t kHilbertRadixMin = 1u << 14;

/// The permutation that puts n points, given by xy(i) -> (x, y) (finite), in Hilbert
/// order over their bounding square: order[k] is the index of the k-th point. Points in
/// one cell keep their input order (the sort is stable). O(n): xy is called twice per
/// point in index order, then a 16-bit radix sort in two passes on the curve index (a
/// comparison sort below kHilbertRadixMin points).
template <class XY>
std::vector<std::uint32_t> hilbert_order(std::size_t n, XY xy) {
  auto array = [n] {  // written once, read a few times: huge pages (core/huge_pages.hpp)
    std::vector<std::uint32_t> v;
    reserve_huge(v, n);
    v.resize(n);
    return v;
  };
  std::vector<std::uint32_t> order = array();
  if (n == 0) return order;
  auto [x_min, y_min] = xy(0);
  double x_max = x_min, y_max = y_min;
  for (std::size_t i = 1; i < n; ++i) {
    const auto [x, y] = xy(i);
    x_min = std::min(x_min, x), x_max = std::max(x_max, x);
    y_min = std::min(y_min, y), y_max = std::max(y_max, y);
  }
  const double extent = std::max(x_max - x_min, y_max - y_min);
  // One scale for both axes keeps the curve's cells square; the largest coordinate maps
  // to the last cell.
  const double scale = extent > 0.0 ? 65535.0 / extent : 0.0;
  std::vector<std::uint32_t> key = array();
  for (std::size_t i = 0; i < n; ++i) {
    const auto [x, y] = xy(i);
    const auto cx = static_cast<std::uint32_t>((x - x_min) * scale);
    const auto cy = static_cast<std::uint32_t>((y - y_min) * scale);
    key[i] = hilbert_index(std::min(cx, 65535u), std::min(cy, 65535u));
  }
  if (n < kHilbertRadixMin) {
    // Few points: a comparison sort of (key, index) is cheaper than the radix sort's two
    // passes over 2^16 counts. The index in the low half keeps equal keys in input order.
    std::vector<std::uint64_t> packed(n);
    for (std::size_t i = 0; i < n; ++i) packed[i] = std::uint64_t{key[i]} << 32 | i;
    std::sort(packed.begin(), packed.end());
    for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(packed[i]);
    return order;
  }
  // LSD radix: low 16 bits into tmp, then high 16 bits into order.
  std::vector<std::uint32_t> tmp = array();
  std::vector<std::uint32_t> count(1u << 16);
  for (std::size_t i = 0; i < n; ++i) ++count[key[i] & 0xFFFFu];
  std::uint32_t sum = 0;
  for (std::uint32_t& c : count) sum += std::exchange(c, sum);
  for (std::size_t i = 0; i < n; ++i) tmp[count[key[i] & 0xFFFFu]++] = static_cast<std::uint32_t>(i);
  std::fill(count.begin(), count.end(), 0u);
  for (std::size_t i = 0; i < n; ++i) ++count[key[i] >> 16];
  sum = 0;
  for (std::uint32_t& c : count) sum += std::exchange(c, sum);
  for (std::uint32_t i : tmp) order[count[key[i] >> 16]++] = i;
  return order;
}

}  // namespace aimpath::surface::detail
