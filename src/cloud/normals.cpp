// Robust weighted PCA normals, edge refits, and the local quadratic (MLS) projection.
#include "aimpath/cloud/normals.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <ranges>
#include <string>
#include <thread>

#include "aimpath/core/error.hpp"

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
// The automatic radius stays within this many tool footprint radii (unless the minimum
// neighbourhood is wider): a fit far wider than the tool is not the surface under it.
constexpr double kCapFactor = 4.0;
constexpr std::size_t kChunk = 1024;
// Seeds: one per sub-cube of edge r / kSeedsPerRadius; a point blends the seeds within
// kBlendRadius · r (about 7 on a surface sampled finely) when it has kMinBlendSeeds.
constexpr int kSeedsPerRadius = 2;
constexpr double kBlendRadius = 0.75;
constexpr std::size_t kMinBlendSeeds = 3;
// Seeds that disagree by more than this are not blended (an edge, or noise too large for
// the radius): well below any crease, well above the fits' own scatter at the radius.
constexpr double kBlendAgreementDeg = 5.0;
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

// Scratch per thread: the neighbourhood and its weights.
struct Work {
  std::vector<Neighbour> nbrs;
  std::vector<Vec3> d;  // p_j − q, contiguous for the fit's passes
  std::vector<double> spatial;
  std::vector<double> weight;
  std::vector<double> residual;
  std::vector<double> abs_residual;
};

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
    for (const Vec3& p : points) {
      if (p.allFinite()) box.extend(p);
    }
    if (box.isEmpty()) return;
    // A margin of 1.5 cells: every point's cell and its neighbours are inside the grid
    // whatever the rounding of (p − origin) / cell.
    origin_ = box.min() - Vec3::Constant(1.5 * cell);
    const Vec3 cells = ((box.max() - origin_) * inv_).array().floor() + 2.0;
    if (!(cells.maxCoeff() < static_cast<double>(kAxis - 1))) return;
    ny_ = static_cast<std::int64_t>(cells.y());
    nz_ = static_cast<std::int64_t>(cells.z());
    std::vector<std::uint32_t> members;  // the cloud indices gridded
    members.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (points[i].allFinite()) members.push_back(static_cast<std::uint32_t>(i));
    }
    const double n_cells = cells.x() * cells.y() * cells.z();
    dense_ = n_cells <= kDenseCellsPerPoint * static_cast<double>(members.size()) + 1024.0;
    if (dense_) {
      // Counting sort by cell; within a cell the cloud order stays.
      std::vector<std::uint32_t> cell_of(members.size());
      start_.assign(static_cast<std::size_t>(n_cells) + 1, 0);
      for (std::size_t k = 0; k < members.size(); ++k) {
        cell_of[k] = static_cast<std::uint32_t>(linear(cell_coords(points[members[k]])));
        ++start_[cell_of[k] + 1];
      }
      for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
      std::vector<std::uint32_t> cursor(start_.begin(), start_.end() - 1);
      order_.resize(members.size());
      for (std::size_t k = 0; k < members.size(); ++k) order_[cursor[cell_of[k]]++] = members[k];
    } else {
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

  /// The points of base for which keep[cloud index] is set, in the same cells.
  Grid(const Grid& base, const std::vector<std::uint8_t>& keep)
      : inv_(base.inv_), origin_(base.origin_), ny_(base.ny_), nz_(base.nz_), usable_(base.usable_),
        dense_(base.dense_) {
    start_.reserve(base.start_.size());
    for (std::size_t k = 0; k + 1 < base.start_.size(); ++k) {
      const auto begin = static_cast<std::uint32_t>(order_.size());
      for (std::uint32_t j = base.start_[k]; j < base.start_[k + 1]; ++j) {
        if (!keep[base.order_[j]]) continue;
        order_.push_back(base.order_[j]);
        sorted_.push_back(base.sorted_[j]);
      }
      if (dense_) {
        start_.push_back(begin);
      } else if (order_.size() > begin) {
        keys_.push_back(base.keys_[k]);
        start_.push_back(begin);
      }
    }
    start_.push_back(static_cast<std::uint32_t>(order_.size()));
  }

  bool usable() const { return usable_; }

  /// Every point within r (<= cell, inclusive) of q into out (unsorted), cleared first.
  void radius(const Vec3& q, double r, std::vector<Neighbour>& out) const {
    out.clear();
    const double r_sq = r * r;
    const auto [cx, cy, cz] = cell_coords(q);
    const auto scan = [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const double d_sq = (sorted_[j] - q).squaredNorm();
        if (d_sq <= r_sq) out.push_back({order_[j], d_sq});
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

  /// One point per sub-cube of edge cell / per_axis that holds any: the lowest cloud
  /// index in it. Sorted by cell, so neighbouring seeds are near in the list.
  std::vector<std::uint32_t> lattice_sample(int per_axis) const {
    std::vector<std::uint32_t> seeds;
    std::vector<std::uint8_t> taken(static_cast<std::size_t>(per_axis * per_axis * per_axis));
    const double inv_sub = inv_ * per_axis;
    for (std::size_t k = 0; k + 1 < start_.size(); ++k) {
      if (start_[k] == start_[k + 1]) continue;
      std::fill(taken.begin(), taken.end(), 0);
      for (std::uint32_t j = start_[k]; j < start_[k + 1]; ++j) {
        const Vec3 c = ((sorted_[j] - origin_) * inv_sub).array().floor();
        const auto sub = [per_axis](double v) { return static_cast<int>(static_cast<std::int64_t>(v) % per_axis); };
        const int slot = (sub(c.x()) * per_axis + sub(c.y())) * per_axis + sub(c.z());
        if (taken[slot]) continue;
        taken[slot] = 1;
        seeds.push_back(order_[j]);
      }
    }
    return seeds;
  }

 private:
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

  double inv_;
  Vec3 origin_ = Vec3::Zero();
  std::int64_t ny_ = 0, nz_ = 0;  // cells along y and z, margins included
  bool usable_ = false;
  bool dense_ = false;
  std::vector<std::uint64_t> keys_;   // sparse: the occupied cells, sorted
  std::vector<std::uint32_t> start_;  // offsets into order_ per cell (dense) or per key, + end
  std::vector<std::uint32_t> order_;  // cloud indices by cell
  std::vector<Vec3> sorted_;          // their points
};

double spatial_weight(double d_sq, double r_sq) { return std::max(0.0, 1.0 - d_sq / r_sq); }

// Neighbours within r of q, or the nearest min_k when fewer (then r grows to reach them).
double gather(const KnnIndex& index, const Vec3& q, double r, std::size_t min_k, Work& w,
              const Grid* grid = nullptr) {
  if (grid != nullptr) {
    grid->radius(q, r, w.nbrs);
  } else {
    index.radius(q, r, w.nbrs);
  }
  if (w.nbrs.size() >= min_k) return r;
  index.knn(q, min_k, w.nbrs);
  double far_sq = 0.0;
  for (const auto& n : w.nbrs) far_sq = std::max(far_sq, n.distance_sq);
  return std::max(r, 1.0001 * std::sqrt(far_sq));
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

// Weighted sums of a plane fit: Σw, Σw d, and the 6 distinct entries of Σw d dᵀ.
struct Sums {
  double sw = 0.0, x = 0.0, y = 0.0, z = 0.0, xx = 0.0, xy = 0.0, xz = 0.0, yy = 0.0, yz = 0.0, zz = 0.0;
  void add(double w, const Vec3& d) {
    const double wx = w * d.x(), wy = w * d.y(), wz = w * d.z();
    sw += w;
    x += wx;
    y += wy;
    z += wz;
    xx += wx * d.x();
    xy += wx * d.y();
    xz += wx * d.z();
    yy += wy * d.y();
    yz += wy * d.z();
    zz += wz * d.z();
  }
  bool plane(const Vec3& origin, Fit& fit, Vec3& e1) const {
    Mat3 outer;
    outer << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return plane_from_sums(sw, Vec3(x, y, z), outer, origin, fit, e1);
  }
};

double tukey(double t) { return std::abs(t) < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0; }

// The robust plane fit at q over the neighbours in w (offsets and spatial weights set).
// Each iteration is one pass: the Tukey weights of the residuals to the current plane at
// the current scale, the sums of the next plane, and the next scale (the new weights' RMS
// residual / 0.910). The first scale is 1.4826 · median|e| to the spatial PCA's plane.
Fit robust_fit(Work& w, const Vec3& q, double r) {
  Fit fit = Fit::none();
  Vec3 e1 = Vec3::UnitX();  // in-plane axis of the largest spread
  const std::size_t n = w.d.size();
  w.weight.resize(n);
  {
    Sums sums;
    for (std::size_t j = 0; j < n; ++j) sums.add(w.spatial[j], w.d[j]);
    if (!sums.plane(q, fit, e1)) return fit;
  }
  const double floor_scale = 1e-6 * r;  // exact data: residuals are rounding
  double scale = 0.0;
  {
    const Vec3 offset = fit.centroid - q;
    w.abs_residual.clear();
    for (std::size_t j = 0; j < n; ++j) {
      if (w.spatial[j] > 0.0) w.abs_residual.push_back(std::abs(fit.normal.dot(w.d[j] - offset)));
    }
    if (!w.abs_residual.empty()) {
      auto mid = w.abs_residual.begin() + static_cast<std::ptrdiff_t>(w.abs_residual.size() / 2);
      std::nth_element(w.abs_residual.begin(), mid, w.abs_residual.end());
      scale = kMadToSigma * *mid;
    }
  }
  for (int it = 0; it < kRobustIterations; ++it) {
    const Vec3 offset = fit.centroid - q;
    const double c = kTukey * std::max(scale, floor_scale);
    const double inv_c = 1.0 / c;
    const double e0 = fit.normal.dot(offset);
    Sums sums;
    double swe2 = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3& d = w.d[j];
      const double e = fit.normal.dot(d) - e0;
      const double wj = w.spatial[j] * tukey(e * inv_c);
      if (wj <= 0.0) continue;
      swe2 += wj * e * e;
      sums.add(wj, d);
    }
    Fit next = fit;
    Vec3 next_e1;
    if (!sums.plane(q, next, next_e1)) break;
    const double turn = next.normal.cross(fit.normal).norm();  // sin of the step's angle
    const double next_scale = std::sqrt(swe2 / sums.sw) / kTukeyRms;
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
  double sw = 0.0, sw2 = 0.0, swe2 = 0.0, su = 0.0, sv = 0.0, su2 = 0.0, sv2 = 0.0;
  std::uint32_t used = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3 d = w.d[j] - offset;
    const double e = fit.normal.dot(d);
    const double wj = w.spatial[j] * tukey(e / c);
    w.weight[j] = wj;
    if (wj <= 0.0) continue;
    ++used;
    const double u = e1.dot(d), v = e2.dot(d);
    sw += wj;
    sw2 += wj * wj;
    swe2 += wj * e * e;
    su += wj * u * u;
    sv += wj * v * v;
    su2 += wj * wj * u * u;
    sv2 += wj * wj * v * v;
  }
  if (!(sw > 0.0)) return fit;
  fit.ok = true;
  fit.used = used;
  const double n_eff = sw * sw / sw2;
  const double dof = n_eff > 4.0 ? n_eff / (n_eff - 3.0) : 4.0;
  fit.noise = std::sqrt(swe2 / sw * dof) / kTukeyRms;
  const double s2 = fit.noise * fit.noise;
  const double var_u = su > 0.0 ? s2 * su2 / (su * su) : 0.0;
  const double var_v = sv > 0.0 ? s2 * sv2 / (sv * sv) : 0.0;
  fit.angle_sigma = std::sqrt(var_u + var_v);
  const double uq = -e1.dot(offset), vq = -e2.dot(offset);  // q from the centroid
  fit.position_sigma = std::sqrt(s2 * sw2 / (sw * sw) + uq * uq * var_u + vq * vq * var_v);
  return fit;
}

void set_spatial(const std::vector<Vec3>& points, const Vec3& q, Work& w, double r) {
  const double r_sq = r * r;
  w.spatial.resize(w.nbrs.size());
  w.d.resize(w.nbrs.size());
  for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
    w.spatial[j] = spatial_weight(w.nbrs[j].distance_sq, r_sq);
    w.d[j] = points[w.nbrs[j].index] - q;
  }
  w.weight.resize(w.nbrs.size());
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

// Runs body(i) for i in [0, n) on `threads` threads, in chunks. body must not throw.
template <class Body>
void parallel_for(std::size_t n, unsigned threads, const Body& body) {
  threads = std::max(1u, std::min(threads, static_cast<unsigned>((n + kChunk - 1) / kChunk)));
  std::atomic<std::size_t> next{0};
  const auto worker = [&]() {
    for (;;) {
      const std::size_t begin = next.fetch_add(kChunk);
      if (begin >= n) return;
      const std::size_t end = std::min(n, begin + kChunk);
      for (std::size_t i = begin; i < end; ++i) body(i);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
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
  weight = w.spatial;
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
  std::vector<double> nn;
  std::vector<Neighbour> nbrs;
  for (std::size_t s : sample) {
    index.knn(points[s], 2, nbrs);
    if (nbrs.size() == 2) nn.push_back(std::sqrt(nbrs[1].distance_sq));
  }
  const double nn_median = std::max(median(nn), 1e-9);
  // Noise comparable to the radius is cut off by the ball (and the density with it): the
  // pilot radius grows until it holds ±3σ of the noise (at most kPilotRounds times).
  double r0 = std::max(options.min_radius, 4.0 * nn_median);
  std::vector<double> density, noise;
  Work w;
  for (int round = 0; round < kPilotRounds; ++round) {
    density.clear();
    noise.clear();
    for (std::size_t s : sample) {
      const Vec3& q = points[s];
      const double r = gather(index, q, r0, options.min_neighbours, w);
      set_spatial(points, q, w, r);
      density.push_back(static_cast<double>(w.nbrs.size()) / (std::numbers::pi * r * r));
      const Fit fit = robust_fit(w, q, r);
      if (fit.ok) noise.push_back(fit.noise);
    }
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
  // Vec3's default constructor leaves memory untouched: the results pass fills every
  // normal and position from the worker threads.
  out.normal.resize(n);
  out.position.resize(n);
  // The per-point statistics start at zero; with a second thread they are filled while
  // the grid is built below (first touching this much memory is slow on some machines).
  const auto zero_statistics = [&out, n] {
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

  const Grid grid_storage(points, r);
  if (zero_fill.joinable()) zero_fill.join();
  const Grid* grid = grid_storage.usable() ? &grid_storage : nullptr;

  // Pass 1: robust fits. By default at seeds (one per r/2 sub-cube of the grid) only, and
  // every other point blends the fits of the seeds within kBlendRadius · r: the fits of
  // points r/2 apart share most of their neighbours, so the blend is as good a fit at a
  // fraction of the cost. A point whose seeds disagree by more than the crease angle (or
  // with too few seeds around) gets its own fit.
  std::vector<Fit> fits(n);
  const auto fit_at = [&](std::size_t i) {
    thread_local Work w;
    const double ri = gather(index, points[i], r, options.min_neighbours, w, grid);
    set_spatial(points, points[i], w, ri);
    fits[i] = robust_fit(w, points[i], ri);
    if (fits[i].ok) fits[i].normal = orient(i, fits[i].normal);
  };
  const double cos_edge = std::cos(options.crease_angle_deg * std::numbers::pi / 180.0);
  // The scan's noise (the median σ_q of the fits made: the seeds, an even sample) and the
  // noise above which a fit straddles an edge.
  double scan_noise = 0.0, edge_noise = 0.0;
  const auto set_edge_noise = [&](auto&& indices) {
    std::vector<double> noises;
    for (std::size_t i : indices) {
      if (fits[i].ok) noises.push_back(fits[i].noise);
    }
    scan_noise = median(std::move(noises));
    edge_noise = options.crease_ratio * std::max(scan_noise, 0.02 * r);
  };
  if (options.every_point || grid == nullptr) {
    parallel_for(n, options.threads, [&](std::size_t i) {
      if (!points[i].allFinite()) {
        fits[i] = Fit::none();
      } else {
        fit_at(i);
      }
    });
    set_edge_noise(std::views::iota(std::size_t{0}, n));
  } else {
    const std::vector<std::uint32_t> seeds = grid->lattice_sample(kSeedsPerRadius);
    parallel_for(seeds.size(), options.threads, [&](std::size_t k) { fit_at(seeds[k]); });
    set_edge_noise(seeds);
    std::vector<std::uint8_t> is_seed(n, 0);
    for (std::uint32_t i : seeds) is_seed[i] = 1;
    const Grid seed_grid(*grid, is_seed);
    const double blend_r = kBlendRadius * r;
    const double cos_agree = std::cos(kBlendAgreementDeg * std::numbers::pi / 180.0);
    const auto blend = [&](std::size_t i) {
      thread_local std::vector<Neighbour> near;
      seed_grid.radius(points[i], blend_r, near);
      if (near.size() < kMinBlendSeeds) return false;
      Vec3 normal_sum = Vec3::Zero(), centroid_sum = Vec3::Zero();
      double weight_sum = 0.0, noise = 0.0, angle_sigma = 0.0, position_sigma = 0.0, used = 0.0;
      for (Neighbour& nb : near) {
        const Fit& fs = fits[nb.index];
        if (!fs.ok || fs.noise > edge_noise) return false;  // an edge: fit this point itself
        const double t = 1.0 - nb.distance_sq / (blend_r * blend_r);
        const double weight = t * t;
        nb.distance_sq = weight;  // kept for the agreement test below
        normal_sum += weight * orient(i, fs.normal);
        centroid_sum += weight * fs.centroid;
        noise += weight * fs.noise;
        angle_sigma += weight * fs.angle_sigma;
        position_sigma += weight * fs.position_sigma;
        used += weight * fs.used;
        weight_sum += weight;
      }
      if (!(weight_sum > 0.0) || !(normal_sum.squaredNorm() > 0.0)) return false;
      Fit f;
      f.normal = normal_sum.normalized();
      for (const Neighbour& nb : near) {
        if (nb.distance_sq > 0.0 && orient(i, fits[nb.index].normal).dot(f.normal) < cos_agree) return false;
      }
      f.centroid = centroid_sum / weight_sum;
      f.noise = noise / weight_sum;
      f.angle_sigma = angle_sigma / weight_sum;
      f.position_sigma = position_sigma / weight_sum;
      f.used = static_cast<std::uint32_t>(std::lround(used / weight_sum));
      f.ok = true;
      fits[i] = f;
      return true;
    };
    parallel_for(n, options.threads, [&](std::size_t i) {
      if (!points[i].allFinite()) {
        fits[i] = Fit::none();
      } else if (!is_seed[i] && !blend(i)) {
        fit_at(i);
      }
    });
  }

  // Pass 2: edges. A fit whose residuals are well above the scan's noise straddles an
  // edge; refit it with the neighbours on its own side (normal-difference rejection).
  std::vector<std::uint8_t> at_edge(n, 0);
  for (std::size_t i = 0; i < n; ++i) at_edge[i] = fits[i].ok && fits[i].noise > edge_noise;
  // the edge points, refitted into their own slots (few: no full-size copy of the fits)
  std::vector<std::size_t> edge_points;
  for (std::size_t i = 0; i < n; ++i) {
    if (at_edge[i]) edge_points.push_back(i);
  }
  std::vector<Fit> refits(edge_points.size(), Fit::none());
  parallel_for(edge_points.size(), options.threads, [&](std::size_t k) {
    const std::size_t i = edge_points[k];
    thread_local Work w;
    const double ri = gather(index, points[i], r, options.min_neighbours, w, grid);
    std::sort(w.nbrs.begin(), w.nbrs.end(),
              [](const Neighbour& a, const Neighbour& b) { return a.distance_sq < b.distance_sq; });
    // This point's side: of the well-fitted neighbours' planes, the one its nearest
    // neighbours lie closest to (sum of squared distances over the kSideProbe nearest).
    const Fit* ref = nullptr;
    double best = std::numeric_limits<double>::infinity();
    const std::size_t probe = std::min(kSideProbe, w.nbrs.size());
    for (const auto& nb : w.nbrs) {
      const Fit& fj = fits[nb.index];
      if (nb.index == i || !fj.ok || at_edge[nb.index]) continue;
      double sum = 0.0;
      for (std::size_t k = 0; k < probe; ++k) {
        const double e = fj.normal.dot(points[w.nbrs[k].index] - fj.centroid);
        sum += e * e;
      }
      if (sum < best) {
        best = sum;
        ref = &fj;
      }
    }
    if (ref == nullptr) return;
    set_spatial(points, points[i], w, ri);
    std::size_t kept = 0;
    for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
      const Fit& fj = fits[w.nbrs[j].index];
      const bool same_side = fj.ok && !at_edge[w.nbrs[j].index] && fj.normal.dot(ref->normal) >= cos_edge;
      if (!same_side && w.nbrs[j].index != i) w.spatial[j] = 0.0;
      if (w.spatial[j] > 0.0) ++kept;
    }
    Fit f = Fit::none();
    if (kept >= 3) f = robust_fit(w, points[i], ri);
    if (!f.ok) {
      f = *ref;  // too few on this side: take the side's normal as it is
      f.centroid = points[i];
    }
    f.normal = orient(i, f.normal);
    refits[k] = f;
  });
  for (std::size_t k = 0; k < edge_points.size(); ++k) {
    if (refits[k].ok) {
      fits[edge_points[k]] = refits[k];
      out.edge[edge_points[k]] = 1;
    }
  }

  // Results, then the optional projection onto a local quadratic.
  const bool smooth = out.smooth_radius > 0.0;
  parallel_for(n, options.threads, [&](std::size_t i) {
    if (!points[i].allFinite()) {
      out.normal[i] = out.position[i] = Vec3::Constant(kNaN);
      return;
    }
    const Fit& f = fits[i];
    out.position[i] = points[i];
    if (!f.ok) {
      out.normal[i] = orient(i, Vec3::UnitZ());
      return;
    }
    out.normal[i] = f.normal;
    out.noise[i] = f.noise;
    out.angle_sigma_rad[i] = f.angle_sigma;
    out.position_sigma[i] = f.noise;
    out.neighbours[i] = f.used;
    if (!smooth) return;
    thread_local Work w;
    const double rs = gather(index, points[i], out.smooth_radius, options.min_neighbours, w,
                             out.smooth_radius <= r ? grid : nullptr);
    set_spatial(points, points[i], w, rs);
    if (out.edge[i]) {
      // keep the projection on this point's side of the edge
      for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
        const Fit& fj = fits[w.nbrs[j].index];
        if (!fj.ok || fj.normal.dot(f.normal) < cos_edge) w.spatial[j] = 0.0;
      }
    }
    const double noise = std::max(f.noise, scan_noise);
    if (const auto proj = quadratic(points, w, points[i], f, noise)) {
      out.position[i] = points[i] + proj->offset * f.normal;
      out.position_sigma[i] = proj->sigma;
    } else {
      // the plane instead: its offset at q
      out.position[i] = points[i] + f.normal.dot(f.centroid - points[i]) * f.normal;
      out.position_sigma[i] = f.position_sigma;
    }
  });
  return out;
}

}  // namespace aimpath::cloud
