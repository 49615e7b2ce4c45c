// Private: the order of 2D points along a Hilbert curve, for incremental Delaunay
// insertion (each point lands next to the one before, so the walk to locate it is short
// and the triangulation's memory follows the plane).
#pragma once

#include <algorithm>
#include <array>
#include <bit>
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

/// The stable permutation that sorts key[0..n): order[k] is the index of the k-th
/// smallest (equal keys in index order). A 16-bit LSD radix sort in two passes (a
/// comparison sort below kHilbertRadixMin keys).
inline std::vector<std::uint32_t> order_by_key(const std::vector<std::uint32_t>& key) {
  const std::size_t n = key.size();
  auto array = [n] {  // written once, read a few times: huge pages (core/huge_pages.hpp)
    std::vector<std::uint32_t> v;
    reserve_huge(v, n);
    v.resize(n);
    return v;
  };
  std::vector<std::uint32_t> order = array();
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

/// A round of brio_order holds at least this many points in expectation (the first one;
/// each later one 7 times the points before it).
inline constexpr std::size_t kBrioFirstRound = 512;

/// The last round of brio_order for n points: the largest r ≤ 7 with n / 8^r ≥
/// kBrioFirstRound (0: a single round, plain Hilbert order).
inline unsigned brio_last_round(std::size_t n) {
  unsigned r = 0;
  while (r < 7 && n / (std::size_t{1} << (3 * (r + 1))) >= kBrioFirstRound) ++r;
  return r;
}

/// The round of the point (x, y) in brio_order, 0 ≤ round ≤ last_round: last_round − the
/// number of leading zero 3-bit groups of a hash of its coordinates (so round
/// last_round − k has probability 7·8^-(k+1), the first round takes the rest). A function
/// of (x, y) alone, −0 and +0 alike: points with the same coordinates share a round.
inline unsigned brio_round(double x, double y, unsigned last_round) {
  auto mix = [](std::uint64_t z) {  // splitmix64's finalizer
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  x += 0.0, y += 0.0;  // −0 -> +0 (round to nearest)
  const std::uint64_t h = mix(std::bit_cast<std::uint64_t>(x) ^ mix(std::bit_cast<std::uint64_t>(y) + 0x9E3779B97F4A7C15ull));
  const auto level = static_cast<unsigned>(std::countl_zero(h)) / 3;
  return last_round - std::min(level, last_round);
}

/// The Hilbert curve index (order 16) of each of n points, given by xy(i) -> (x, y)
/// (finite), over their bounding square; xy is called twice per point in index order.
/// With last_round > 0, brio_order's key instead: brio_round << 29 | index >> 3.
template <class XY>
std::vector<std::uint32_t> hilbert_keys(std::size_t n, XY xy, unsigned last_round = 0) {
  std::vector<std::uint32_t> key;
  reserve_huge(key, n);
  key.resize(n);
  if (n == 0) return key;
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
  for (std::size_t i = 0; i < n; ++i) {
    const auto [x, y] = xy(i);
    const auto cx = static_cast<std::uint32_t>((x - x_min) * scale);
    const auto cy = static_cast<std::uint32_t>((y - y_min) * scale);
    key[i] = hilbert_index(std::min(cx, 65535u), std::min(cy, 65535u));
    if (last_round > 0) key[i] = brio_round(x, y, last_round) << 29 | key[i] >> 3;
  }
  return key;
}

/// The permutation that puts n points, given by xy(i) -> (x, y) (finite), in Hilbert
/// order over their bounding square: order[k] is the index of the k-th point. Points in
/// one cell keep their input order (the sort is stable). O(n): xy is called twice per
/// point in index order, then a 16-bit radix sort in two passes on the curve index (a
/// comparison sort below kHilbertRadixMin points).
template <class XY>
std::vector<std::uint32_t> hilbert_order(std::size_t n, XY xy) {
  return order_by_key(hilbert_keys(n, xy));
}

/// Insertion order for incremental Delaunay (BRIO, Amenta, Choi & Rote, "Incremental
/// constructions con BRIO", 2003): the points in rounds (brio_round: a pseudo-random
/// sample by a hash of the coordinates, each round about 7 times the points of all
/// rounds before it, the first at least kBrioFirstRound), each round in Hilbert order
/// (hilbert_keys; the index's last 3 bits dropped to make room for the round). The
/// sparse early rounds spread over the whole domain, so a later point never falls into
/// the long thin triangles of a half-built frontier (a plain Hilbert order's flips).
/// order[k] is the index of the k-th point; a stable sort: points with the same (x, y)
/// keep their input order (they share round and key). Below 8·kBrioFirstRound points a
/// single round: hilbert_order exactly.
template <class XY>
std::vector<std::uint32_t> brio_order(std::size_t n, XY xy) {
  return order_by_key(hilbert_keys(n, xy, brio_last_round(n)));
}

}  // namespace aimpath::surface::detail
