// Robust weighted PCA normals, edge refits, and the local quadratic (MLS) projection.
#include "aimpath/cloud/normals.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <thread>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTukey = 4.685;         // 95 % efficiency at Gaussian noise
constexpr double kMadToSigma = 1.4826;   // median |e| of N(0, σ) is σ / 1.4826
constexpr int kRobustIterations = 3;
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
// Nearest neighbours whose distances to a candidate plane decide an edge point's side.
constexpr std::size_t kSideProbe = 8;
// Tukey-weighted residuals of N(0, σ) have RMS 0.910 σ (numerical integral at 4.685):
// the noise estimate is divided by it.
constexpr double kTukeyRms = 0.910;  // points per work item between the threads

struct Fit {
  Vec3 normal = Vec3::UnitZ();
  Vec3 centroid = Vec3::Zero();
  Vec3 e1 = Vec3::UnitX(), e2 = Vec3::UnitY();
  double noise = 0.0;
  double angle_sigma = 0.0;
  double position_sigma = 0.0;  // of the plane at the query's projection
  std::uint32_t used = 0;
  bool ok = false;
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
// contiguous in memory, with no tree descent and no sorting. Cell keys pack 21 bits per
// axis; a cloud wider than 2^21 cells falls back to the KD-tree (usable() false).
class Grid {
 public:
  Grid(const std::vector<Vec3>& points, double cell) : inv_(1.0 / cell) {
    Eigen::AlignedBox3d box;
    box.setEmpty();
    for (const Vec3& p : points) {
      if (p.allFinite()) box.extend(p);
    }
    if (box.isEmpty()) return;
    origin_ = box.min() - Vec3::Constant(cell);  // one empty cell of margin
    const Vec3 cells = (box.max() - origin_) * inv_ + Vec3::Constant(2.0);
    if (!(cells.maxCoeff() < static_cast<double>(kAxis - 1))) return;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
    keyed.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (points[i].allFinite()) keyed.emplace_back(key_of(points[i]), static_cast<std::uint32_t>(i));
    }
    std::sort(keyed.begin(), keyed.end());
    order_.reserve(keyed.size());
    sorted_.reserve(keyed.size());
    for (std::size_t k = 0; k < keyed.size(); ++k) {
      if (k == 0 || keyed[k].first != keyed[k - 1].first) {
        keys_.push_back(keyed[k].first);
        start_.push_back(static_cast<std::uint32_t>(k));
      }
      order_.push_back(keyed[k].second);
      sorted_.push_back(points[keyed[k].second]);
    }
    start_.push_back(static_cast<std::uint32_t>(keyed.size()));
    usable_ = true;
  }

  bool usable() const { return usable_; }

  /// Every point within r (<= cell, inclusive) of q into out (unsorted), cleared first.
  void radius(const Vec3& q, double r, std::vector<Neighbour>& out) const {
    out.clear();
    const double r_sq = r * r;
    const Eigen::Vector3d c = ((q - origin_) * inv_).array().floor();
    const std::int64_t cx = static_cast<std::int64_t>(c.x()), cy = static_cast<std::int64_t>(c.y()),
                       cz = static_cast<std::int64_t>(c.z());
    for (std::int64_t x = cx - 1; x <= cx + 1; ++x) {
      for (std::int64_t y = cy - 1; y <= cy + 1; ++y) {
        // the column's three cells are consecutive keys
        const std::uint64_t lo = pack(x, y, cz - 1), hi = pack(x, y, cz + 1);
        auto it = std::lower_bound(keys_.begin(), keys_.end(), lo);
        for (; it != keys_.end() && *it <= hi; ++it) {
          const std::size_t k = static_cast<std::size_t>(it - keys_.begin());
          for (std::uint32_t j = start_[k]; j < start_[k + 1]; ++j) {
            const double d_sq = (sorted_[j] - q).squaredNorm();
            if (d_sq <= r_sq) out.push_back({order_[j], d_sq});
          }
        }
      }
    }
  }

 private:
  static constexpr std::int64_t kAxis = std::int64_t{1} << 21;

  static std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
    // cells are >= 1 inside the margin, so x, y, z − 1 >= 0 for every query of a point
    return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) |
           static_cast<std::uint64_t>(z);
  }
  std::uint64_t key_of(const Vec3& p) const {
    const Vec3 c = ((p - origin_) * inv_).array().floor();
    return pack(static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()),
                static_cast<std::int64_t>(c.z()));
  }

  double inv_;
  Vec3 origin_ = Vec3::Zero();
  bool usable_ = false;
  std::vector<std::uint64_t> keys_;   // sorted, unique
  std::vector<std::uint32_t> start_;  // keys_.size() + 1 offsets into order_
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
bool plane_from_sums(double sw, const Vec3& sum, const Mat3& outer, const Vec3& origin, Fit& fit) {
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
  fit.e1 = eig.eigenvectors().col(2).normalized();
  fit.e2 = fit.normal.cross(fit.e1);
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
  bool plane(const Vec3& origin, Fit& fit) const {
    Mat3 outer;
    outer << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return plane_from_sums(sw, Vec3(x, y, z), outer, origin, fit);
  }
};

double tukey(double t) { return std::abs(t) < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0; }

// The robust plane fit at q over the neighbours in w (offsets and spatial weights set).
// Each iteration is one pass: the Tukey weights of the residuals to the current plane at
// the current scale, the sums of the next plane, and the next scale (the new weights' RMS
// residual / 0.910). The first scale is 1.4826 · median|e| to the spatial PCA's plane.
Fit robust_fit(Work& w, const Vec3& q, double r) {
  Fit fit;
  const std::size_t n = w.d.size();
  w.weight.resize(n);
  {
    Sums sums;
    for (std::size_t j = 0; j < n; ++j) sums.add(w.spatial[j], w.d[j]);
    if (!sums.plane(q, fit)) return fit;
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
    if (!sums.plane(q, next)) break;
    fit = next;
    scale = std::sqrt(swe2 / sums.sw) / kTukeyRms;
  }
  // Final pass: the weights that belong to the final plane, and the header's statistics.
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
    const double u = fit.e1.dot(d), v = fit.e2.dot(d);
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
  const double uq = -fit.e1.dot(offset), vq = -fit.e2.dot(offset);  // q from the centroid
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
  thread_local std::vector<Vec6> rows;
  thread_local std::vector<double> h, weight;
  rows.resize(n);
  h.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3 d = points[w.nbrs[j].index] - q;
    const double u = fit.e1.dot(d), v = fit.e2.dot(d);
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
  out.normal.assign(n, Vec3::Constant(kNaN));
  out.position.assign(n, Vec3::Constant(kNaN));
  out.noise.assign(n, 0.0);
  out.position_sigma.assign(n, 0.0);
  out.angle_sigma_rad.assign(n, 0.0);
  out.neighbours.assign(n, 0);
  out.edge.assign(n, 0);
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
  const Grid* grid = grid_storage.usable() ? &grid_storage : nullptr;

  // Pass 1: robust fits everywhere.
  std::vector<Fit> fits(n);
  parallel_for(n, options.threads, [&](std::size_t i) {
    if (!points[i].allFinite()) return;
    thread_local Work w;
    const double ri = gather(index, points[i], r, options.min_neighbours, w, grid);
    set_spatial(points, points[i], w, ri);
    fits[i] = robust_fit(w, points[i], ri);
    if (fits[i].ok) fits[i].normal = orient(i, fits[i].normal);
  });

  // Pass 2: edges. A fit whose residuals are well above the scan's noise straddles an
  // edge; refit it with the neighbours on its own side (normal-difference rejection).
  std::vector<double> noises;
  noises.reserve(n);
  for (const Fit& f : fits) {
    if (f.ok) noises.push_back(f.noise);
  }
  const double scan_noise = median(noises);
  const double edge_noise = options.crease_ratio * std::max(scan_noise, 0.02 * r);
  const double cos_edge = std::cos(options.crease_angle_deg * std::numbers::pi / 180.0);
  std::vector<std::uint8_t> at_edge(n, 0);
  for (std::size_t i = 0; i < n; ++i) at_edge[i] = fits[i].ok && fits[i].noise > edge_noise;
  // the edge points, refitted into their own slots (few: no full-size copy of the fits)
  std::vector<std::size_t> edge_points;
  for (std::size_t i = 0; i < n; ++i) {
    if (at_edge[i]) edge_points.push_back(i);
  }
  std::vector<Fit> refits(edge_points.size());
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
    Fit f;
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
    if (!points[i].allFinite()) return;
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
