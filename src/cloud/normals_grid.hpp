// The neighbourhoods of the normal fits: a uniform cell grid over the points for radius
// queries at the fit radius, and the gather of a point's neighbours (from the grid or the
// KD-tree) into a fit's scratch.
// Private to src/cloud, included by normals.cpp: the definitions are in an unnamed
// namespace, so the normals are one translation unit and the fits inline into the passes
// as they did when they were one file (and a test may include this for its own copy).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "aimpath/cloud/knn.hpp"
#include "aimpath/core/huge_pages.hpp"
#include "aimpath/core/types.hpp"
#include "normals_fit.hpp"

namespace aimpath::cloud {
namespace {

// A uniform grid of cubes of edge `cell` over the finite points, for the radius queries of
// the main passes (radius <= cell): a query reads the 3 × 3 columns of 3 cells around it,
// contiguous in memory, with no tree descent. Where the box holds at most a few cells per
// point (a scan, whatever its shape, at the tool's radius) the cells are a dense array,
// filled by a counting sort, and a column is one offset; otherwise the occupied cells are
// sorted keys found by binary search. Keys pack 21 bits per axis; a cloud wider than 2^21
// cells falls back to the KD-tree (usable() false).
class Grid {
 public:
  /// Over every finite point.
  Grid(const std::vector<Vec3>& points, double cell) : inv_(1.0 / cell) {
    Eigen::AlignedBox3d box;
    box.setEmpty();
    std::size_t finite = 0;
    for (const Vec3& p : points) {
      if (!p.allFinite()) continue;
      box.extend(p);
      ++finite;
    }
    if (box.isEmpty()) return;
    // A margin of 1.5 cells: every point's cell and its neighbours are inside the grid
    // whatever the rounding of (p − origin) / cell.
    origin_ = box.min() - Vec3::Constant(1.5 * cell);
    const Vec3 cells = ((box.max() - origin_) * inv_).array().floor() + 2.0;
    if (!(cells.maxCoeff() < static_cast<double>(kAxis - 1))) return;
    ny_ = static_cast<std::int64_t>(cells.y());
    nz_ = static_cast<std::int64_t>(cells.z());
    const double n_cells = cells.x() * cells.y() * cells.z();
    dense_ = n_cells <= kDenseCellsPerPoint * static_cast<double>(finite) + 1024.0;
    if (dense_) {
      // Counting sort by cell; within a cell the cloud order stays. No per-point
      // temporaries (the cell is computed again: cheaper than first touching 4 MB per
      // million points), start_ is the scatter's cursor and is shifted back afterwards.
      start_.assign(static_cast<std::size_t>(n_cells) + 1, 0);
      for (const Vec3& p : points) {
        if (p.allFinite()) ++start_[static_cast<std::size_t>(linear(cell_coords(p))) + 1];
      }
      for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
      reserve_huge(order_, finite);
      reserve_huge(sorted_, finite);
      order_.resize(finite);
      sorted_.resize(finite);
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (!points[i].allFinite()) continue;
        const std::uint32_t slot = start_[static_cast<std::size_t>(linear(cell_coords(points[i])))]++;
        order_[slot] = static_cast<std::uint32_t>(i);
        sorted_[slot] = points[i];
      }
      // start_[c] is now where cell c + 1 begins
      std::copy_backward(start_.begin(), start_.end() - 1, start_.end());
      start_[0] = 0;
      usable_ = true;
      return;
    }
    {
      std::vector<std::uint32_t> members;  // the cloud indices gridded
      members.reserve(finite);
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (points[i].allFinite()) members.push_back(static_cast<std::uint32_t>(i));
      }
      std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
      keyed.reserve(members.size());
      for (std::uint32_t i : members) {
        const auto c = cell_coords(points[i]);
        keyed.emplace_back(pack(c[0], c[1], c[2]), i);
      }
      std::sort(keyed.begin(), keyed.end());
      order_.reserve(keyed.size());
      for (std::size_t k = 0; k < keyed.size(); ++k) {
        if (k == 0 || keyed[k].first != keyed[k - 1].first) {
          keys_.push_back(keyed[k].first);
          start_.push_back(static_cast<std::uint32_t>(k));
        }
        order_.push_back(keyed[k].second);
      }
      start_.push_back(static_cast<std::uint32_t>(keyed.size()));
    }
    sorted_.resize(order_.size());
    for (std::size_t k = 0; k < order_.size(); ++k) sorted_[k] = points[order_[k]];
    usable_ = true;
  }

  bool usable() const { return usable_; }

  /// Every point within r (<= cell, inclusive) of q into out (unsorted), cleared first;
  /// each neighbour's index is its slot in this grid's order (for a grid of seeds: the
  /// seed's place in the seeds' list, lattice()).
  void radius_slots(const Vec3& q, double r, std::vector<Neighbour>& out) const {
    out.clear();
    if (!dense_) {
      visit(q, r, [&](std::uint32_t j, double d_sq, const Vec3&) { out.push_back({j, d_sq}); });
      return;
    }
    const double r_sq = r * r;
    std::size_t k = 0;
    candidates(q, [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const double d_sq = (sorted_[j] - q).squaredNorm();
        out[k] = {j, d_sq};
        k += d_sq <= r_sq ? 1 : 0;  // written always, kept when near: no branch to mispredict
      }
    }, [&](std::size_t n) { out.resize(n); });
    out.resize(k);
  }
  /// The points within r (<= cell, inclusive) of q into w.nbrs (cloud indices), with the
  /// offsets p − q and the spatial weights at r filled in (what set_spatial does, without
  /// reading the cloud again).
  void gather(const Vec3& q, double r, Work& w) const {
    const double r_sq = r * r;
    if (!dense_) {
      w.nbrs.clear();
      w.x.clear();
      w.y.clear();
      w.z.clear();
      w.spatial.clear();
      visit(q, r, [&](std::uint32_t j, double d_sq, const Vec3& d) {
        w.nbrs.push_back({order_[j], d_sq});
        w.x.push_back(d.x());
        w.y.push_back(d.y());
        w.z.push_back(d.z());
        w.spatial.push_back(spatial_weight(d_sq, r_sq));
      });
      return;
    }
    std::size_t k = 0;
    candidates(q, [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const Vec3 d = sorted_[j] - q;
        const double d_sq = d.squaredNorm();
        w.slot[k] = j;
        w.x[k] = d.x();
        w.y[k] = d.y();
        w.z[k] = d.z();
        w.spatial[k] = d_sq;
        k += d_sq <= r_sq ? 1 : 0;  // as in radius_slots
      }
    }, [&](std::size_t n) {
      w.slot.resize(n);
      w.x.resize(n);
      w.y.resize(n);
      w.z.resize(n);
      w.spatial.resize(n);
    });
    w.nbrs.resize(k);
    for (std::size_t m = 0; m < k; ++m) {
      w.nbrs[m] = {order_[w.slot[m]], w.spatial[m]};
      w.spatial[m] = spatial_weight(w.spatial[m], r_sq);
    }
    w.x.resize(k);
    w.y.resize(k);
    w.z.resize(k);
    w.spatial.resize(k);
  }

  /// Dense grids: the 9 runs of slots (3 × 3 columns of 3 cells) around q's cell; calls
  /// size(total) once with their total length, then scan(begin, end) per run.
  template <class Scan, class Size>
  void candidates(const Vec3& q, const Scan& scan, const Size& size) const {
    const auto [cx, cy, cz] = cell_coords(q);
    std::array<std::uint32_t, 18> runs;
    std::size_t total = 0, m = 0;
    for (std::int64_t x = cx - 1; x <= cx + 1; ++x) {
      for (std::int64_t y = cy - 1; y <= cy + 1; ++y) {
        const auto c = static_cast<std::size_t>(linear({x, y, cz - 1}));
        runs[m++] = start_[c];
        runs[m++] = start_[c + 3];  // each column's three cells are consecutive
        total += start_[c + 3] - start_[c];
      }
    }
    size(total);
    for (std::size_t k = 0; k < m; k += 2) scan(runs[k], runs[k + 1]);
  }
  /// Calls f(slot, |p − q|², p − q) for every point p within r (<= cell, inclusive) of q.
  template <class F>
  void visit(const Vec3& q, double r, const F& f) const {
    const double r_sq = r * r;
    const auto [cx, cy, cz] = cell_coords(q);
    const auto scan = [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const Vec3 d = sorted_[j] - q;
        const double d_sq = d.squaredNorm();
        if (d_sq <= r_sq) f(j, d_sq, d);
      }
    };
    for (std::int64_t x = cx - 1; x <= cx + 1; ++x) {
      if (dense_) {
        // each column's three cells are consecutive
        for (std::int64_t y = cy - 1; y <= cy + 1; ++y) {
          const auto c = static_cast<std::size_t>(linear({x, y, cz - 1}));
          scan(start_[c], start_[c + 3]);
        }
        continue;
      }
      // The keys of the columns (x, cy − 1 … cy + 1) are one run, sorted by y then z: one
      // search, then a scan that skips the cells outside z's three (few on a 2.5D scan).
      const auto z_lo = static_cast<std::uint64_t>(cz - 1), z_hi = static_cast<std::uint64_t>(cz + 1);
      const std::uint64_t lo = pack(x, cy - 1, cz - 1), hi = pack(x, cy + 1, cz + 1);
      auto it = std::lower_bound(keys_.begin(), keys_.end(), lo);
      for (; it != keys_.end() && *it <= hi; ++it) {
        const std::uint64_t z = *it & (kAxis - 1);
        if (z < z_lo || z > z_hi) continue;
        const std::size_t k = static_cast<std::size_t>(it - keys_.begin());
        scan(start_[k], start_[k + 1]);
      }
    }
  }

  /// The grid of seeds: one point per sub-cube of edge cell / per_axis that holds any (the
  /// first of it in this grid's order), in the same cells. Its order() is the seeds' list,
  /// sorted by cell, so that neighbouring seeds are near in it; a seed's slot is its place.
  Grid lattice(int per_axis) const {
    Grid g;
    g.inv_ = inv_;
    g.origin_ = origin_;
    g.ny_ = ny_;
    g.nz_ = nz_;
    g.usable_ = usable_;
    g.dense_ = dense_;
    g.keys_ = keys_;  // every occupied cell holds a seed
    g.start_.reserve(start_.size());
    std::vector<std::uint8_t> taken(static_cast<std::size_t>(per_axis * per_axis * per_axis));
    const double inv_sub = inv_ * per_axis;
    for (std::size_t k = 0; k + 1 < start_.size(); ++k) {
      g.start_.push_back(static_cast<std::uint32_t>(g.order_.size()));
      if (start_[k] == start_[k + 1]) continue;
      std::fill(taken.begin(), taken.end(), 0);
      for (std::uint32_t j = start_[k]; j < start_[k + 1]; ++j) {
        const Vec3 c = ((sorted_[j] - origin_) * inv_sub).array().floor();
        const auto sub = [per_axis](double v) { return static_cast<int>(static_cast<std::int64_t>(v) % per_axis); };
        const int slot = (sub(c.x()) * per_axis + sub(c.y())) * per_axis + sub(c.z());
        if (taken[slot]) continue;
        taken[slot] = 1;
        g.order_.push_back(order_[j]);
        g.sorted_.push_back(sorted_[j]);
      }
    }
    g.start_.push_back(static_cast<std::uint32_t>(g.order_.size()));
    return g;
  }
  /// The cloud indices gridded, by slot.
  const std::vector<std::uint32_t>& order() const { return order_; }

 private:
  Grid() = default;  // for lattice()

  static constexpr std::int64_t kAxis = std::int64_t{1} << 21;
  static constexpr double kDenseCellsPerPoint = 4.0;

  static std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
    // a point's cell is >= 1 (the margin), so x, y, z − 1 >= 0 for every query of a point
    return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) |
           static_cast<std::uint64_t>(z);
  }
  std::array<std::int64_t, 3> cell_coords(const Vec3& p) const {
    const Vec3 c = ((p - origin_) * inv_).array().floor();
    return {static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()), static_cast<std::int64_t>(c.z())};
  }
  std::int64_t linear(const std::array<std::int64_t, 3>& c) const { return (c[0] * ny_ + c[1]) * nz_ + c[2]; }

  double inv_ = 0.0;
  Vec3 origin_ = Vec3::Zero();
  std::int64_t ny_ = 0, nz_ = 0;  // cells along y and z, margins included
  bool usable_ = false;
  bool dense_ = false;
  std::vector<std::uint64_t> keys_;   // sparse: the occupied cells, sorted
  std::vector<std::uint32_t> start_;  // offsets into order_ per cell (dense) or per key, + end
  std::vector<std::uint32_t> order_;  // cloud indices by cell
  std::vector<Vec3> sorted_;          // their points
};

// Neighbours within r of q, or the nearest min_k when fewer (then r grows to reach them),
// with their offsets and spatial weights at the radius returned (set_spatial) in w.
double gather(const KnnIndex& index, const std::vector<Vec3>& points, const Vec3& q, double r,
              std::size_t min_k, Work& w, const Grid* grid = nullptr) {
  if (grid != nullptr) {
    grid->gather(q, r, w);
    if (w.nbrs.size() >= min_k) return r;
  } else {
    index.radius(q, r, w.nbrs);
    if (w.nbrs.size() >= min_k) {
      set_spatial(points, q, w, r);
      return r;
    }
  }
  index.knn(q, min_k, w.nbrs);
  double far_sq = 0.0;
  for (const auto& n : w.nbrs) far_sq = std::max(far_sq, n.distance_sq);
  const double grown = std::max(r, 1.0001 * std::sqrt(far_sq));
  set_spatial(points, q, w, grown);
  return grown;
}

}  // namespace
}  // namespace aimpath::cloud
