// Robust weighted PCA normals, edge refits, and the local quadratic (MLS) projection.
#include "aimpath/cloud/normals.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <memory>
#include <numbers>
#include <random>
#include <ranges>
#include <string>
#include <thread>

#include "aimpath/core/error.hpp"
#include "aimpath/core/default_init_allocator.hpp"
#include "aimpath/core/huge_pages.hpp"
#include "aimpath/core/parallel_for.hpp"

namespace aimpath::cloud {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTukey = 4.685;         // 95 % efficiency at Gaussian noise
constexpr double kMadToSigma = 1.4826;   // median |e| of N(0, σ) is σ / 1.4826
constexpr int kRobustIterations = 3;
// A reweighting step that turns the normal by less than this (radians) and changes the
// scale by less than this fraction ends the iterations early.
constexpr double kConvergedTurn = 1e-3;
constexpr double kConvergedScale = 0.02;
constexpr int kQuadraticIterations = 2;
// Predicted RMS approach error = kAngleFactor · σ / (r² √ρ) for the Epanechnikov weight
// (see the header; from the weighted least-squares slope variance over a uniform disc).
constexpr double kAngleFactor = 1.95;
constexpr std::size_t kPilotSamples = 2000;
constexpr int kPilotRounds = 4;
constexpr std::size_t kPilotChunk = 128;  // the pilot's work items: few points, dear fits
// The automatic radius stays within this many tool footprint radii (unless the minimum
// neighbourhood is wider): a fit far wider than the tool is not the surface under it.
constexpr double kCapFactor = 4.0;
constexpr std::size_t kChunk = 1024;
// Seeds: one per sub-cube of edge r / kSeedsPerRadius; a point blends the seeds within
// kBlendRadius · r (about 7 on a surface sampled finely) when it has kMinBlendSeeds.
constexpr int kSeedsPerRadius = 2;
constexpr double kBlendRadius = 0.75;
constexpr std::size_t kMinBlendSeeds = 3;
// A seed whose normal is further from a point's blend than this many of its own approach
// 1σ (angle_sigma, the RMS of its about Rayleigh-distributed angle error: beyond 3σ chance
// explains a disagreement with odds of e⁻⁹), clamped to [kBlendAgreementDeg,
// kBlendAgreementMaxDeg], is not blended and the point is fitted itself: an edge, a bend
// too sharp for the blend (a 15 cm pipe's flank), or noise too large for the radius.
// A flat 5° sent one point in ten of the scan to a fit of its own, each noisier than
// the blend it replaced; above ~6.5° the blend lags the bend of the pipe's flank.
constexpr double kBlendAgreementSigmas = 3.0;
constexpr double kBlendAgreementDeg = 5.0;
constexpr double kBlendAgreementMaxDeg = 6.5;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Nearest neighbours whose distances to a candidate plane decide an edge point's side.
constexpr std::size_t kSideProbe = 8;
// Tukey-weighted residuals of N(0, σ) have RMS 0.910 σ (numerical integral at 4.685):
// the noise estimate is divided by it.
constexpr double kTukeyRms = 0.910;  // points per work item between the threads

// A plane fit at a point. The default constructor leaves it uninitialized, so that the
// per-point array of fits is first touched by the threads that fill it (on a machine
// where a page fault is dear, a serial zero-fill of 80 MB costs more than the fits);
// none() is the fit that failed.
struct Fit {
  Vec3 normal;
  Vec3 centroid;
  double noise;
  double angle_sigma;
  double position_sigma;  // of the plane at the query's projection
  std::uint32_t used;
  bool ok;

  Fit() {}  // NOLINT: deliberately uninitialized (above)
  static Fit none() {
    Fit f;
    f.normal = Vec3::UnitZ();
    f.centroid = Vec3::Zero();
    f.noise = f.angle_sigma = f.position_sigma = 0.0;
    f.used = 0;
    f.ok = false;
    return f;
  }
};

// Scratch per thread: the neighbourhood and its weights. The offsets p_j − q are kept as
// three arrays (x, y, z): the fit's passes run over them two neighbours at a time. The
// gather sizes its arrays for every candidate and keeps only the near ones: a
// DefaultInitVector does not zero them first.
using Doubles = DefaultInitVector<double>;

struct Work {
  std::vector<Neighbour> nbrs;
  Doubles x, y, z;  // p_j − q
  Doubles spatial;
  DefaultInitVector<std::uint32_t> slot;  // the gather's candidates
  std::vector<double> abs_residual;
};

// The large arrays of a 10⁶-point run (~150 MB) are reserved on transparent huge pages
// (reserve_huge, core/huge_pages.hpp): first touching 4 KiB pages would cost ~0.4 s of CPU
// in page faults on a VM.

double spatial_weight(double d_sq, double r_sq) { return std::max(0.0, 1.0 - d_sq / r_sq); }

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

void set_spatial(const std::vector<Vec3>& points, const Vec3& q, Work& w, double r);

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

// The plane of weighted sums about origin (the query, within r of every point: one pass
// of sums, no cancellation to fear): weighted centroid and least-eigenvalue eigenvector.
// e1 is set to the direction of the largest spread (in the plane).
bool plane_from_sums(double sw, const Vec3& sum, const Mat3& outer, const Vec3& origin, Fit& fit, Vec3& e1) {
  if (!(sw > 0.0)) return false;
  const Vec3 mean = sum / sw;
  const Mat3 cov = outer / sw - mean * mean.transpose();
  const double scale = cov.trace();
  if (!(scale > 0.0) || !std::isfinite(scale)) return false;
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(cov / scale);
  // eigenvalues ascending: 0 = normal; a line (two tiny eigenvalues) has no plane
  if (!(eig.eigenvalues()[1] > 1e-9)) return false;
  fit.normal = eig.eigenvectors().col(0).normalized();
  e1 = eig.eigenvectors().col(2).normalized();
  fit.centroid = origin + mean;
  return fit.normal.allFinite();
}

// Two lanes of doubles (the GCC/Clang vector extension: one SSE2 register on x86-64, NEON
// on AArch64, plain code elsewhere). The fit's passes run two neighbours per step, each
// sum in two partial sums added at the end: the same numbers whatever the thread.
using V2 = double __attribute__((vector_size(16)));
using V2i = long long __attribute__((vector_size(16)));

inline V2 load2(const double* p) {
  V2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline double lanes(V2 v) { return v[0] + v[1]; }
// Tukey's biweight (1 − t²)² for |t| < 1, else 0, two lanes at once, times s.
inline V2 tukey2(V2 t, V2 s) {
  const V2 zero = {0.0, 0.0};
  V2 u = 1.0 - t * t;
  u = (V2)((V2i)u & (u > zero));  // the lanes where 1 − t² > 0, else +0 (bitwise: GCC and Clang)
  return s * u * u;
}

// Weighted sums of a plane fit: Σw, Σw d, and the 6 distinct entries of Σw d dᵀ, in lanes.
struct Sums2 {
  V2 sw{}, x{}, y{}, z{}, xx{}, xy{}, xz{}, yy{}, yz{}, zz{};
  void add(V2 w, V2 dx, V2 dy, V2 dz) {
    const V2 wx = w * dx, wy = w * dy, wz = w * dz;
    sw += w;
    x += wx;
    y += wy;
    z += wz;
    xx += wx * dx;
    xy += wx * dy;
    xz += wx * dz;
    yy += wy * dy;
    yz += wy * dz;
    zz += wz * dz;
  }
  bool plane(const Vec3& origin, Fit& fit, Vec3& e1, double& total) const {
    Mat3 outer;
    const double sxy = lanes(xy), sxz = lanes(xz), syz = lanes(yz);
    outer << lanes(xx), sxy, sxz, sxy, lanes(yy), syz, sxz, syz, lanes(zz);
    total = lanes(sw);
    return plane_from_sums(total, Vec3(lanes(x), lanes(y), lanes(z)), outer, origin, fit, e1);
  }
};

// The robust plane fit at q over the neighbours in w (offsets and spatial weights set).
// Each iteration is one pass: the Tukey weights of the residuals to the current plane at
// the current scale, the sums of the next plane, and the next scale (the new weights' RMS
// residual / 0.910). The first scale is 1.4826 · median|e| to the spatial PCA's plane.
Fit robust_fit(Work& w, const Vec3& q, double r) {
  Fit fit = Fit::none();
  Vec3 e1 = Vec3::UnitX();  // in-plane axis of the largest spread
  const std::size_t n = w.x.size();
  // pad to whole steps: a neighbour at the query with zero weight adds nothing
  const std::size_t padded = n + (n & 1);
  w.x.resize(padded, 0.0);
  w.y.resize(padded, 0.0);
  w.z.resize(padded, 0.0);
  w.spatial.resize(padded, 0.0);
  const double* px = w.x.data();
  const double* py = w.y.data();
  const double* pz = w.z.data();
  const double* ps = w.spatial.data();
  double total = 0.0;
  {
    Sums2 sums;
    for (std::size_t j = 0; j < padded; j += 2) sums.add(load2(ps + j), load2(px + j), load2(py + j), load2(pz + j));
    if (!sums.plane(q, fit, e1, total)) return fit;
  }
  const double floor_scale = 1e-6 * r;  // exact data: residuals are rounding
  double scale = 0.0;
  {
    const double e0 = fit.normal.dot(fit.centroid - q);
    const double nx = fit.normal.x(), ny = fit.normal.y(), nz = fit.normal.z();
    w.abs_residual.clear();
    for (std::size_t j = 0; j < n; ++j) {
      if (ps[j] > 0.0) w.abs_residual.push_back(std::abs(nx * px[j] + ny * py[j] + nz * pz[j] - e0));
    }
    if (!w.abs_residual.empty()) {
      auto mid = w.abs_residual.begin() + static_cast<std::ptrdiff_t>(w.abs_residual.size() / 2);
      std::nth_element(w.abs_residual.begin(), mid, w.abs_residual.end());
      scale = kMadToSigma * *mid;
    }
  }
  for (int it = 0; it < kRobustIterations; ++it) {
    const double c = kTukey * std::max(scale, floor_scale);
    const V2 inv_c = V2{1.0, 1.0} / c;
    const V2 e0 = V2{1.0, 1.0} * fit.normal.dot(fit.centroid - q);
    const V2 nx = V2{1.0, 1.0} * fit.normal.x(), ny = V2{1.0, 1.0} * fit.normal.y(),
             nz = V2{1.0, 1.0} * fit.normal.z();
    Sums2 sums;
    V2 swe2{};
    for (std::size_t j = 0; j < padded; j += 2) {
      const V2 dx = load2(px + j), dy = load2(py + j), dz = load2(pz + j);
      const V2 e = nx * dx + ny * dy + nz * dz - e0;
      const V2 wj = tukey2(e * inv_c, load2(ps + j));
      swe2 += wj * e * e;
      sums.add(wj, dx, dy, dz);
    }
    Fit next = fit;
    Vec3 next_e1;
    double sw = 0.0;
    if (!sums.plane(q, next, next_e1, sw)) break;
    const double turn = next.normal.cross(fit.normal).norm();  // sin of the step's angle
    const double next_scale = std::sqrt(lanes(swe2) / sw) / kTukeyRms;
    const bool converged = turn < kConvergedTurn && std::abs(next_scale - scale) <= kConvergedScale * scale;
    fit = next;
    e1 = next_e1;
    scale = next_scale;
    if (converged) break;  // another pass would move the plane by less than rounding matters
  }
  // Final pass: the weights that belong to the final plane, and the header's statistics.
  const Vec3 e2 = fit.normal.cross(e1);
  const Vec3 offset = fit.centroid - q;
  const double c = kTukey * std::max(scale, floor_scale);
  const V2 one = {1.0, 1.0};
  const V2 inv_c = one / c;
  const V2 ox = one * offset.x(), oy = one * offset.y(), oz = one * offset.z();
  const V2 nx = one * fit.normal.x(), ny = one * fit.normal.y(), nz = one * fit.normal.z();
  const V2 ux = one * e1.x(), uy = one * e1.y(), uz = one * e1.z();
  const V2 vx = one * e2.x(), vy = one * e2.y(), vz = one * e2.z();
  V2 sw2{}, swe2{}, su{}, sv{}, su2{}, sv2{}, swv{};
  V2i used2{};
  for (std::size_t j = 0; j < padded; j += 2) {
    const V2 dx = load2(px + j) - ox, dy = load2(py + j) - oy, dz = load2(pz + j) - oz;
    const V2 e = nx * dx + ny * dy + nz * dz;
    const V2 wj = tukey2(e * inv_c, load2(ps + j));
    used2 -= wj > V2{};  // −1 per lane with weight
    const V2 u = ux * dx + uy * dy + uz * dz, v = vx * dx + vy * dy + vz * dz;
    const V2 wu2 = wj * u * u, wv2 = wj * v * v;
    swv += wj;
    sw2 += wj * wj;
    swe2 += wj * e * e;
    su += wu2;
    sv += wv2;
    su2 += wj * wu2;
    sv2 += wj * wv2;
  }
  const double sw = lanes(swv);
  if (!(sw > 0.0)) return fit;
  fit.ok = true;
  fit.used = static_cast<std::uint32_t>(used2[0] + used2[1]);
  const double n_eff = sw * sw / lanes(sw2);
  const double dof = n_eff > 4.0 ? n_eff / (n_eff - 3.0) : 4.0;
  fit.noise = std::sqrt(lanes(swe2) / sw * dof) / kTukeyRms;
  const double s2 = fit.noise * fit.noise;
  const double su_ = lanes(su), sv_ = lanes(sv);
  const double var_u = su_ > 0.0 ? s2 * lanes(su2) / (su_ * su_) : 0.0;
  const double var_v = sv_ > 0.0 ? s2 * lanes(sv2) / (sv_ * sv_) : 0.0;
  fit.angle_sigma = std::sqrt(var_u + var_v);
  const double uq = -e1.dot(offset), vq = -e2.dot(offset);  // q from the centroid
  fit.position_sigma = std::sqrt(s2 * lanes(sw2) / (sw * sw) + uq * uq * var_u + vq * vq * var_v);
  (void)total;
  return fit;
}

void set_spatial(const std::vector<Vec3>& points, const Vec3& q, Work& w, double r) {
  const double r_sq = r * r;
  const std::size_t n = w.nbrs.size();
  w.spatial.resize(n);
  w.x.resize(n);
  w.y.resize(n);
  w.z.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    w.spatial[j] = spatial_weight(w.nbrs[j].distance_sq, r_sq);
    const Vec3 d = points[w.nbrs[j].index] - q;
    w.x[j] = d.x();
    w.y[j] = d.y();
    w.z[j] = d.z();
  }
}

void check_options(const NormalOptions& o) {
  const auto bad = [](double v) { return !(v >= 0.0) || !std::isfinite(v); };
  if (bad(o.radius)) throw InputError("normals: radius must be a length >= 0 in metres");
  if (bad(o.min_radius)) throw InputError("normals: min_radius must be a length >= 0 in metres");
  if (bad(o.max_radius)) throw InputError("normals: max_radius must be a length >= 0 in metres");
  if (!std::isfinite(o.smooth_radius))
    throw InputError("normals: smooth_radius must be a length in metres (< 0: the normal radius)");
  if (!(o.target_angle_deg > 0.0) || !std::isfinite(o.target_angle_deg))
    throw InputError("normals: target_angle_deg must be > 0");
  if (o.min_neighbours < 3) throw InputError("normals: min_neighbours must be at least 3");
  if (!(o.crease_ratio > 0.0) || !(o.crease_angle_deg > 0.0))
    throw InputError("normals: crease_ratio and crease_angle_deg must be > 0");
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Runs body(i) for i in [0, n) on `threads` threads (0 counts as 1), in chunks. body must
// not throw.
template <class Body>
void parallel_for(std::size_t n, unsigned threads, const Body& body, std::size_t chunk = kChunk) {
  aimpath::parallel_for(n, std::max(1u, threads), chunk, body);
}

// Quadratic w = c0 + c1 u + c2 v + c3 u² + c4 uv + c5 v² in q's frame (n, e1, e2), fitted
// robustly over the smoothing neighbourhood; returns c0 (the surface's offset along n at q)
// and its 1σ, or nullopt when the neighbourhood cannot carry six coefficients.
struct Projection {
  double offset = 0.0;
  double sigma = 0.0;
};
std::optional<Projection> quadratic(const std::vector<Vec3>& points, Work& w, const Vec3& q,
                                    const Fit& fit, double noise) {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  const std::size_t n = w.nbrs.size();
  if (n < 12) return std::nullopt;
  const Vec3 e1 = fit.normal.unitOrthogonal(), e2 = fit.normal.cross(e1);  // any in-plane frame
  thread_local std::vector<Vec6> rows;
  thread_local std::vector<double> h, weight;
  rows.resize(n);
  h.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3 d = points[w.nbrs[j].index] - q;
    const double u = e1.dot(d), v = e2.dot(d);
    rows[j] << 1.0, u, v, u * u, u * v, v * v;
    h[j] = fit.normal.dot(d);
  }
  weight.assign(w.spatial.begin(), w.spatial.end());
  Vec6 c = Vec6::Zero();
  Mat6 m;
  const double scale = std::max(noise, 1e-9);
  for (int it = 0; it <= kQuadraticIterations; ++it) {
    m.setZero();
    Vec6 b = Vec6::Zero();
    for (std::size_t j = 0; j < n; ++j) {
      if (weight[j] <= 0.0) continue;
      m.noalias() += weight[j] * rows[j] * rows[j].transpose();
      b.noalias() += weight[j] * h[j] * rows[j];
    }
    Eigen::LDLT<Mat6> ldlt(m);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return std::nullopt;
    c = ldlt.solve(b);
    if (!c.allFinite()) return std::nullopt;
    if (it == kQuadraticIterations) {
      // 1σ of c0: σ² (M⁻¹ Q M⁻¹)_00 with Q = Σ w² x xᵀ
      Mat6 qm = Mat6::Zero();
      for (std::size_t j = 0; j < n; ++j) {
        if (weight[j] > 0.0) qm.noalias() += weight[j] * weight[j] * rows[j] * rows[j].transpose();
      }
      const Vec6 e0 = ldlt.solve(Vec6::Unit(0));
      const double var = noise * noise * e0.dot(qm * e0);
      return Projection{c[0], std::sqrt(std::max(0.0, var))};
    }
    const double limit = kTukey * scale;
    for (std::size_t j = 0; j < n; ++j) {
      const double t = (h[j] - rows[j].dot(c)) / limit;
      weight[j] = std::abs(t) < 1.0 ? w.spatial[j] * (1.0 - t * t) * (1.0 - t * t) : 0.0;
    }
  }
  return std::nullopt;
}

}  // namespace

RadiusChoice choose_normal_radius(const PointCloud& cloud, const KnnIndex& index,
                                  const NormalOptions& options) {
  check_options(options);
  const std::size_t n = index.size();
  if (n < 3) {
    throw ProcessingError("normals: " + std::to_string(n) + " finite point(s), at least 3 needed");
  }
  const auto& points = cloud.points;  // neighbours are cloud indices
  // Pilot: neighbours of a seeded sample at 4 median nearest-neighbour distances (~20
  // points), or the tool footprint if larger.
  std::vector<std::size_t> sample(std::min(n, kPilotSamples));  // cloud indices
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  for (std::size_t k = 0; k < sample.size(); ++k) {
    sample[k] = index.cloud_index(n <= kPilotSamples ? k : pick(rng));
  }
  // (the sample's queries on the worker threads, each into its own place: the medians are
  // the same whatever the threads)
  const auto finite_only = [](std::vector<double>& v) { std::erase_if(v, [](double x) { return std::isnan(x); }); };
  std::vector<double> nn(sample.size(), kNaN);
  parallel_for(sample.size(), options.threads, [&](std::size_t k) {
    thread_local std::vector<Neighbour> nbrs;
    index.knn(points[sample[k]], 2, nbrs);
    if (nbrs.size() == 2) nn[k] = std::sqrt(nbrs[1].distance_sq);
  }, kPilotChunk);
  finite_only(nn);
  const double nn_median = std::max(median(nn), 1e-9);
  // Noise comparable to the radius is cut off by the ball (and the density with it): the
  // pilot radius grows until it holds ±3σ of the noise (at most kPilotRounds times).
  double r0 = std::max(options.min_radius, 4.0 * nn_median);
  std::vector<double> density, noise;
  for (int round = 0; round < kPilotRounds; ++round) {
    density.assign(sample.size(), 0.0);
    noise.assign(sample.size(), kNaN);
    parallel_for(sample.size(), options.threads, [&](std::size_t k) {
      thread_local Work w;
      const Vec3& q = points[sample[k]];
      const double r = gather(index, points, q, r0, options.min_neighbours, w);
      density[k] = static_cast<double>(w.nbrs.size()) / (std::numbers::pi * r * r);
      const Fit fit = robust_fit(w, q, r);
      if (fit.ok) noise[k] = fit.noise;
    }, kPilotChunk);
    finite_only(noise);
    const double sigma = median(noise);
    if (3.0 * sigma <= r0) break;
    r0 = std::max(2.0 * r0, 3.0 * sigma);
  }
  RadiusChoice choice;
  const double rho = std::max(median(density), 1e-12);
  choice.spacing = 1.0 / std::sqrt(rho);
  choice.noise = median(noise);
  const double theta = options.target_angle_deg * std::numbers::pi / 180.0;
  const double r_noise = std::sqrt(kAngleFactor * choice.noise / (theta * std::sqrt(rho)));
  const double r_count =
      std::sqrt(3.0 * static_cast<double>(options.min_neighbours) / (std::numbers::pi * rho));
  choice.needed = std::max({options.min_radius, r_noise, r_count});
  const double cap = options.max_radius > 0.0 ? options.max_radius
                                              : std::max(kCapFactor * options.min_radius, r_count);
  choice.radius = std::min(choice.needed, std::max(cap, options.min_radius));
  return choice;
}

PointNormals estimate_normals(const PointCloud& cloud, const NormalOptions& options,
                              std::span<const Vec3> reference) {
  return estimate_normals(cloud, KnnIndex(cloud), options, reference);
}

PointNormals estimate_normals(const PointCloud& cloud, const KnnIndex& index,
                              const NormalOptions& options, std::span<const Vec3> reference) {
  check_options(options);
  if (!reference.empty() && reference.size() != cloud.size()) {
    throw InputError("normals: " + std::to_string(reference.size()) + " reference normals for " +
                     std::to_string(cloud.size()) + " points");
  }
  PointNormals out;
  if (options.radius > 0.0) {
    out.radius = options.radius;
    out.choice.radius = options.radius;
    if (index.size() < 3) {
      throw ProcessingError("normals: " + std::to_string(index.size()) +
                            " finite point(s), at least 3 needed");
    }
  } else {
    out.choice = choose_normal_radius(cloud, index, options);
    out.radius = out.choice.radius;
    out.automatic_radius = true;
  }
  out.smooth_radius = options.smooth_radius < 0.0 ? out.radius : options.smooth_radius;
  const std::size_t n = cloud.size();
  const bool smooth = out.smooth_radius > 0.0;
  // Vec3's default constructor leaves memory untouched: the fit passes fill every normal
  // and position from the worker threads (first touching memory is slow on some machines:
  // no serial fill, no full-size array of fits that would be copied into the results).
  reserve_huge(out.normal, n);
  reserve_huge(out.position, n);
  out.normal.resize(n);
  out.position.resize(n);
  // The per-point statistics start at zero; with a second thread they are filled while
  // the grid is built below.
  const auto zero_statistics = [&out, n] {
    reserve_huge(out.noise, n);
    reserve_huge(out.position_sigma, n);
    reserve_huge(out.angle_sigma_rad, n);
    reserve_huge(out.neighbours, n);
    out.noise.assign(n, 0.0);
    out.position_sigma.assign(n, 0.0);
    out.angle_sigma_rad.assign(n, 0.0);
    out.neighbours.assign(n, 0);
    out.edge.assign(n, 0);
  };
  std::jthread zero_fill;
  if (options.threads > 1) {
    zero_fill = std::jthread(zero_statistics);
  } else {
    zero_statistics();
  }
  // Each fit's plane as normal · p = plane_offset (the edge pass and the smoothing's
  // fallback need it); filled, like the normals, by the fit passes.
  const std::unique_ptr<double[]> plane_offset(new double[n]);
  advise_huge_pages(plane_offset.get(), n * sizeof(double));
  const std::vector<Vec3>& points = cloud.points;
  const double r = out.radius;

  const auto orient = [&](std::size_t i, Vec3 nrm) {
    Vec3 side;
    if (!reference.empty() && reference[i].allFinite() && reference[i].squaredNorm() > 0.0) {
      side = reference[i];
    } else if (options.p_V_viewpoint) {
      side = *options.p_V_viewpoint - points[i];
    } else {
      side = Vec3::UnitZ();
    }
    return nrm.dot(side) < 0.0 ? Vec3(-nrm) : nrm;
  };
  // A point's fit into the results (the fits live there: a point with a fit has
  // neighbours > 0). Without smoothing these are final; with it, position_sigma holds the
  // plane's until the projection below replaces it.
  const auto store = [&](std::size_t i, const Fit& f) {
    if (!points[i].allFinite()) {
      out.normal[i] = out.position[i] = Vec3::Constant(kNaN);
      plane_offset[i] = kNaN;
      return;  // the statistics stay zero
    }
    out.position[i] = points[i];
    if (!f.ok) {
      out.normal[i] = orient(i, Vec3::UnitZ());
      plane_offset[i] = 0.0;
      out.noise[i] = out.angle_sigma_rad[i] = out.position_sigma[i] = 0.0;
      out.neighbours[i] = 0;
      return;
    }
    out.normal[i] = f.normal;
    plane_offset[i] = f.normal.dot(f.centroid);
    out.noise[i] = f.noise;
    out.angle_sigma_rad[i] = f.angle_sigma;
    out.position_sigma[i] = smooth ? f.position_sigma : f.noise;
    out.neighbours[i] = f.used;
  };
  const auto has_fit = [&](std::size_t i) { return out.neighbours[i] > 0; };

  const Grid grid_storage(points, r);
  if (zero_fill.joinable()) zero_fill.join();
  const Grid* grid = grid_storage.usable() ? &grid_storage : nullptr;

  // Pass 1: robust fits. By default at seeds (one per r/2 sub-cube of the grid) only, and
  // every other point blends the fits of the seeds within kBlendRadius · r: the fits of
  // points r/2 apart share most of their neighbours, so the blend is as good a fit at a
  // fraction of the cost. A point whose seeds disagree by more than the crease angle (or
  // with too few seeds around) gets its own fit.
  const auto fit_at = [&](std::size_t i) {
    thread_local Work w;
    const double ri = gather(index, points, points[i], r, options.min_neighbours, w, grid);
    Fit f = robust_fit(w, points[i], ri);
    if (f.ok) f.normal = orient(i, f.normal);
    return f;
  };
  const double cos_edge = std::cos(options.crease_angle_deg * std::numbers::pi / 180.0);
  // The scan's noise (the median σ_q of the fits made: the seeds, an even sample) and the
  // noise above which a fit straddles an edge.
  double scan_noise = 0.0, edge_noise = 0.0;
  const auto set_edge_noise = [&](auto&& indices) {
    std::vector<double> noises;
    for (std::size_t i : indices) {
      if (has_fit(i)) noises.push_back(out.noise[i]);
    }
    scan_noise = median(std::move(noises));
    edge_noise = options.crease_ratio * std::max(scan_noise, 0.02 * r);
  };
  // 1: the fit straddles an edge (its residuals well above the scan's noise)
  std::vector<std::uint8_t> at_edge(n, 0);
  const auto mark_edge = [&](std::size_t i) { at_edge[i] = has_fit(i) && out.noise[i] > edge_noise; };
  if (options.every_point || grid == nullptr) {
    parallel_for(n, options.threads, [&](std::size_t i) {
      store(i, points[i].allFinite() ? fit_at(i) : Fit::none());
    });
    set_edge_noise(std::views::iota(std::size_t{0}, n));
    parallel_for(n, options.threads, mark_edge);
  } else {
    const Grid seed_grid = grid->lattice(kSeedsPerRadius);
    const std::vector<std::uint32_t>& seeds = seed_grid.order();  // slot k holds seeds[k]
    // the seeds' fits again, compact and in the seed grid's order (its slots) for the blend
    std::vector<Fit> seed_fits;
    reserve_huge(seed_fits, seeds.size());
    seed_fits.resize(seeds.size());
    // the cosine of the angle by which a point's blend may differ from each seed (above)
    std::vector<double> cos_agree(seeds.size());
    parallel_for(seeds.size(), options.threads, [&](std::size_t k) {
      seed_fits[k] = fit_at(seeds[k]);
      store(seeds[k], seed_fits[k]);
      cos_agree[k] = std::cos(std::clamp(kBlendAgreementSigmas * seed_fits[k].angle_sigma,
                                         kBlendAgreementDeg * kRadPerDeg, kBlendAgreementMaxDeg * kRadPerDeg));
    });
    set_edge_noise(seeds);
    std::vector<std::uint8_t> is_seed(n, 0);
    for (std::uint32_t i : seeds) is_seed[i] = 1;
    const double blend_r = kBlendRadius * r;
    const auto blend = [&](std::size_t i, Fit& f) {
      thread_local std::vector<Neighbour> near;
      thread_local std::vector<Vec3> oriented;  // the seeds' normals on i's side
      seed_grid.radius_slots(points[i], blend_r, near);
      if (near.size() < kMinBlendSeeds) return false;
      oriented.clear();
      Vec3 normal_sum = Vec3::Zero(), centroid_sum = Vec3::Zero();
      double weight_sum = 0.0, noise = 0.0, angle_sigma = 0.0, position_sigma = 0.0, used = 0.0;
      for (Neighbour& nb : near) {
        const Fit& fs = seed_fits[nb.index];
        if (!fs.ok || fs.noise > edge_noise) return false;  // an edge: fit this point itself
        const double t = 1.0 - nb.distance_sq / (blend_r * blend_r);
        const double weight = t * t;
        nb.distance_sq = weight;  // kept for the agreement test below
        oriented.push_back(orient(i, fs.normal));
        normal_sum += weight * oriented.back();
        centroid_sum += weight * fs.centroid;
        noise += weight * fs.noise;
        angle_sigma += weight * fs.angle_sigma;
        position_sigma += weight * fs.position_sigma;
        used += weight * fs.used;
        weight_sum += weight;
      }
      if (!(weight_sum > 0.0) || !(normal_sum.squaredNorm() > 0.0)) return false;
      f.normal = normal_sum.normalized();
      for (std::size_t k = 0; k < near.size(); ++k) {
        if (near[k].distance_sq > 0.0 && oriented[k].dot(f.normal) < cos_agree[near[k].index]) return false;
      }
      f.centroid = centroid_sum / weight_sum;
      f.noise = noise / weight_sum;
      f.angle_sigma = angle_sigma / weight_sum;
      f.position_sigma = position_sigma / weight_sum;
      f.used = static_cast<std::uint32_t>(std::lround(used / weight_sum));
      f.ok = true;
      return true;
    };
    parallel_for(n, options.threads, [&](std::size_t i) {
      if (!is_seed[i]) {
        Fit f;
        if (!points[i].allFinite()) {
          f = Fit::none();
        } else if (!blend(i, f)) {
          f = fit_at(i);
        }
        store(i, f);
      }
      mark_edge(i);
    });
  }

  // Pass 2: edges. A fit whose residuals are well above the scan's noise straddles an
  // edge; refit it with the neighbours on its own side (normal-difference rejection).
  // the edge points, refitted into their own slots (few: no full-size copy of the fits)
  std::vector<std::size_t> edge_points;
  for (std::size_t i = 0; i < n; ++i) {
    if (at_edge[i]) edge_points.push_back(i);
  }
  std::vector<Fit> refits(edge_points.size(), Fit::none());
  parallel_for(edge_points.size(), options.threads, [&](std::size_t k) {
    const std::size_t i = edge_points[k];
    thread_local Work w;
    const double ri = gather(index, points, points[i], r, options.min_neighbours, w, grid);
    std::sort(w.nbrs.begin(), w.nbrs.end(),
              [](const Neighbour& a, const Neighbour& b) { return a.distance_sq < b.distance_sq; });
    // This point's side: of the well-fitted neighbours' planes, the one its nearest
    // neighbours lie closest to (sum of squared distances over the kSideProbe nearest).
    std::size_t ref = n;  // none
    double best = std::numeric_limits<double>::infinity();
    const std::size_t probe = std::min(kSideProbe, w.nbrs.size());
    for (const auto& nb : w.nbrs) {
      const std::size_t j = nb.index;
      if (j == i || !has_fit(j) || at_edge[j]) continue;
      double sum = 0.0;
      for (std::size_t k = 0; k < probe; ++k) {
        const double e = out.normal[j].dot(points[w.nbrs[k].index]) - plane_offset[j];
        sum += e * e;
      }
      if (sum < best) {
        best = sum;
        ref = j;
      }
    }
    if (ref == n) return;
    set_spatial(points, points[i], w, ri);
    std::size_t kept = 0;
    for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
      const std::size_t m = w.nbrs[j].index;
      const bool same_side = has_fit(m) && !at_edge[m] && out.normal[m].dot(out.normal[ref]) >= cos_edge;
      if (!same_side && m != i) w.spatial[j] = 0.0;
      if (w.spatial[j] > 0.0) ++kept;
    }
    Fit f = Fit::none();
    if (kept >= 3) f = robust_fit(w, points[i], ri);
    if (!f.ok) {
      // too few on this side: take the side's normal as it is
      f.normal = out.normal[ref];
      f.centroid = points[i];
      f.noise = out.noise[ref];
      f.angle_sigma = out.angle_sigma_rad[ref];
      f.position_sigma = out.position_sigma[ref];
      f.used = out.neighbours[ref];
      f.ok = true;
    }
    f.normal = orient(i, f.normal);
    refits[k] = f;
  });
  for (std::size_t k = 0; k < edge_points.size(); ++k) {
    if (refits[k].ok) {
      store(edge_points[k], refits[k]);
      out.edge[edge_points[k]] = 1;
    }
  }
  if (!smooth) return out;

  // The optional projection onto a local quadratic.
  parallel_for(n, options.threads, [&](std::size_t i) {
    if (!has_fit(i)) return;
    Fit f;
    f.normal = out.normal[i];
    thread_local Work w;
    gather(index, points, points[i], out.smooth_radius, options.min_neighbours, w,
           out.smooth_radius <= r ? grid : nullptr);
    if (out.edge[i]) {
      // keep the projection on this point's side of the edge
      for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
        const std::size_t m = w.nbrs[j].index;
        if (!has_fit(m) || out.normal[m].dot(f.normal) < cos_edge) w.spatial[j] = 0.0;
      }
    }
    const double noise = std::max(out.noise[i], scan_noise);
    if (const auto proj = quadratic(points, w, points[i], f, noise)) {
      out.position[i] = points[i] + proj->offset * f.normal;
      out.position_sigma[i] = proj->sigma;
    } else {
      // the plane instead: its offset at q (position_sigma is the plane's already)
      out.position[i] = points[i] + (plane_offset[i] - f.normal.dot(points[i])) * f.normal;
    }
  });
  return out;
}

}  // namespace aimpath::cloud
