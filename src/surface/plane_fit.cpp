#include "aimpath/surface/plane_fit.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::surface {
namespace {

// sqrt(lambda_mid / lambda_max) of the scatter below this: the points are collinear (the
// spread across the line is below 1e-7 of its length). The eigenvalues are exact only to
// eps · lambda_max, so the ratio cannot resolve less than sqrt(eps) = 1.5e-8.
constexpr double kCollinearRatio = 1e-7;
// A RANSAC triple whose edge vectors make an angle with sine below this spans no plane.
constexpr double kDegenerateTripleSine = 1e-10;
// Rousseeuw & Leroy's consistency factor: sigma = 1.4826 (1 + 5 / (n - p)) sqrt(med r^2)
// for Gaussian noise, and the cut 2.5 sigma they use for the reweighting step.
constexpr double kMadToSigma = 1.4826;
constexpr double kPreliminaryCutSigmas = 2.5;

// Points relative to the centroid, structure-of-arrays so the O(n) passes stream.
struct Recentred {
  Vec3 centroid_V = Vec3::Zero();
  std::vector<double> x, y, z;
  std::size_t size() const { return x.size(); }
};

// Plane n·q = e in recentred coordinates q = p - centroid.
struct LocalPlane {
  Vec3 n = Vec3::UnitZ();
  double e = 0.0;
};

// First and second moments of the points within `threshold` of a plane, and their
// residual statistics, gathered in one pass.
struct Moments {
  std::size_t count = 0;
  Vec3 sum = Vec3::Zero();
  Mat3 sum_outer = Mat3::Zero();
  double sum_r2 = 0.0;
  double max_abs_r = 0.0;
};

Moments inlier_moments(const Recentred& q, const LocalPlane& plane, double threshold) {
  const double a = plane.n.x(), b = plane.n.y(), c = plane.n.z(), e = plane.e;
  double cnt = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0, sr2 = 0, rmax = 0;
  const std::size_t n = q.size();
  const double* xs = q.x.data();
  const double* ys = q.y.data();
  const double* zs = q.z.data();
  for (std::size_t i = 0; i < n; ++i) {
    const double x = xs[i], y = ys[i], z = zs[i];
    const double r = a * x + b * y + c * z - e;
    const double ar = std::abs(r);
    // Branch-free mask: inlier fractions near 50 % would defeat the branch predictor.
    const double w = ar <= threshold ? 1.0 : 0.0;
    cnt += w;
    sx += w * x;
    sy += w * y;
    sz += w * z;
    sxx += w * x * x;
    sxy += w * x * y;
    sxz += w * x * z;
    syy += w * y * y;
    syz += w * y * z;
    szz += w * z * z;
    sr2 += w * r * r;
    rmax = std::max(rmax, w * ar);
  }
  Moments m;
  m.count = static_cast<std::size_t>(cnt);
  m.sum = Vec3(sx, sy, sz);
  m.sum_outer << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
  m.sum_r2 = sr2;
  m.max_abs_r = rmax;
  return m;
}

// Least-squares plane (smallest principal axis of the scatter) or nothing when the
// points do not span a plane.
struct Scatter {
  Vec3 mean = Vec3::Zero();
  Eigen::SelfAdjointEigenSolver<Mat3> eigen;
};

Scatter scatter_of(const Moments& m) {
  Scatter s;
  const double k = static_cast<double>(m.count);
  s.mean = m.sum / k;
  const Mat3 cov = m.sum_outer / k - s.mean * s.mean.transpose();
  s.eigen.compute(cov);
  return s;
}

bool spans_plane(const Scatter& s) {
  const Vec3 lambda = s.eigen.eigenvalues().cwiseMax(0.0);
  return lambda(2) > 0.0 && std::sqrt(lambda(1) / lambda(2)) >= kCollinearRatio;
}

LocalPlane plane_of(const Scatter& s) {
  LocalPlane p;
  p.n = s.eigen.eigenvectors().col(0).normalized();
  p.e = p.n.dot(s.mean);
  return p;
}

[[noreturn]] void bad_option(const char* name, double value, const char* expected) {
  std::ostringstream msg;
  msg << "PlaneFitOptions." << name << ": " << value << ", expected " << expected;
  throw InputError(msg.str());
}

void check_options(const PlaneFitOptions& o) {
  if (o.max_iterations == 0) bad_option("max_iterations", 0, ">= 1");
  if (!(o.confidence > 0.0 && o.confidence <= 1.0)) bad_option("confidence", o.confidence, "in (0, 1]");
  if (o.score_sample < 3) bad_option("score_sample", static_cast<double>(o.score_sample), ">= 3");
  if (!(std::isfinite(o.inlier_threshold) && o.inlier_threshold >= 0.0))
    bad_option("inlier_threshold", o.inlier_threshold, "a finite value >= 0 (0: estimate)");
  if (!(std::isfinite(o.threshold_sigmas) && o.threshold_sigmas > 0.0))
    bad_option("threshold_sigmas", o.threshold_sigmas, "a finite value > 0");
  if (!(std::isfinite(o.min_inlier_threshold) && o.min_inlier_threshold >= 0.0))
    bad_option("min_inlier_threshold", o.min_inlier_threshold, "a finite value >= 0");
  if (!(o.flat_rms >= 0.0)) bad_option("flat_rms", o.flat_rms, ">= 0");
  if (!(o.flat_inlier_fraction >= 0.0 && o.flat_inlier_fraction <= 1.0))
    bad_option("flat_inlier_fraction", o.flat_inlier_fraction, "in [0, 1]");
}

// Recentres the finite points and gathers the scatter of all of them in the same pass
// (relative to the first point, which lies inside the cloud, so the raw sums carry no
// 5e5 m offsets).
Recentred recentre(const PointCloud& cloud, Scatter& all) {
  Recentred q;
  Vec3 shift = Vec3::Zero();
  Vec3 sum = Vec3::Zero();
  Mat3 sum_outer = Mat3::Zero();
  std::size_t n = 0;
  for (const Vec3& p : cloud.points) {
    if (!p.allFinite()) continue;
    if (n == 0) shift = p;
    const Vec3 d = p - shift;
    sum += d;
    sum_outer.noalias() += d * d.transpose();
    ++n;
  }
  if (n == 0) return q;
  Moments m;
  m.count = n;
  m.sum = sum;
  m.sum_outer = sum_outer;
  all = scatter_of(m);
  q.centroid_V = shift + all.mean;
  q.x.reserve(n);
  q.y.reserve(n);
  q.z.reserve(n);
  for (const Vec3& p : cloud.points) {
    if (!p.allFinite()) continue;
    const Vec3 d = p - q.centroid_V;
    q.x.push_back(d.x());
    q.y.push_back(d.y());
    q.z.push_back(d.z());
  }
  return q;
}

// Iterations needed to draw one all-inlier triple with probability `confidence` when a
// fraction w of the points are inliers.
std::size_t needed_iterations(double w, double confidence, std::size_t cap) {
  if (confidence >= 1.0 || w <= 0.0) return cap;
  const double all_in = w * w * w;
  if (all_in >= 1.0) return 0;
  const double n = std::log(1.0 - confidence) / std::log(1.0 - all_in);
  return n >= static_cast<double>(cap) ? cap : static_cast<std::size_t>(std::ceil(n));
}

struct Hypothesis {
  LocalPlane plane;
  double score = std::numeric_limits<double>::infinity();  // lower is better
  double sigma = 0.0;                                       // LMedS scale (auto mode)
  bool found = false;
};

// Seeded RANSAC over a random subsample: MSAC cost with a given threshold, the median of
// squared residuals (LMedS) when the threshold is to be estimated.
Hypothesis ransac(const Recentred& q, const PlaneFitOptions& o, std::mt19937_64& rng) {
  const std::size_t n = q.size();
  const std::size_t m = std::min(n, o.score_sample);
  std::vector<std::size_t> pick(n);
  for (std::size_t i = 0; i < n; ++i) pick[i] = i;
  for (std::size_t i = 0; i < m && m < n; ++i) {
    std::uniform_int_distribution<std::size_t> d(i, n - 1);
    std::swap(pick[i], pick[d(rng)]);
  }
  std::vector<double> sx(m), sy(m), sz(m);
  for (std::size_t i = 0; i < m; ++i) {
    sx[i] = q.x[pick[i]];
    sy[i] = q.y[pick[i]];
    sz[i] = q.z[pick[i]];
  }
  const bool fixed = o.inlier_threshold > 0.0;
  const double t2 = o.inlier_threshold * o.inlier_threshold;
  std::vector<double> r2(m);

  Hypothesis best;
  std::size_t needed = o.max_iterations;
  std::uniform_int_distribution<std::size_t> draw(0, m - 1);
  const std::size_t max_attempts = 20 * o.max_iterations + 100;
  std::size_t iterations = 0;
  for (std::size_t attempt = 0; attempt < max_attempts && iterations < std::max(needed, o.min_iterations) &&
                                iterations < o.max_iterations;
       ++attempt) {
    const std::size_t i0 = draw(rng), i1 = draw(rng), i2 = draw(rng);
    if (i0 == i1 || i0 == i2 || i1 == i2) continue;
    const Vec3 a(sx[i0], sy[i0], sz[i0]);
    const Vec3 u = Vec3(sx[i1], sy[i1], sz[i1]) - a;
    const Vec3 v = Vec3(sx[i2], sy[i2], sz[i2]) - a;
    const Vec3 normal = u.cross(v);
    if (normal.squaredNorm() <= kDegenerateTripleSine * kDegenerateTripleSine * u.squaredNorm() * v.squaredNorm())
      continue;
    ++iterations;
    LocalPlane h;
    h.n = normal.normalized();
    h.e = h.n.dot(a);
    const double na = h.n.x(), nb = h.n.y(), nc = h.n.z(), ne = h.e;
    for (std::size_t i = 0; i < m; ++i) {
      const double r = na * sx[i] + nb * sy[i] + nc * sz[i] - ne;
      r2[i] = r * r;
    }
    double score = 0.0;
    if (fixed) {
      for (std::size_t i = 0; i < m; ++i) score += std::min(r2[i], t2);
    } else {
      const auto mid = r2.begin() + static_cast<std::ptrdiff_t>(m / 2);
      std::nth_element(r2.begin(), mid, r2.end());
      score = *mid;
    }
    if (score >= best.score) continue;
    best.plane = h;
    best.score = score;
    best.found = true;
    // Re-estimate the inlier fraction for the adaptive stop.
    double cut2 = t2;
    if (!fixed) {
      const double dof = m > 3 ? static_cast<double>(m - 3) : 1.0;
      best.sigma = kMadToSigma * (1.0 + 5.0 / dof) * std::sqrt(score);
      const double cut = std::max(kPreliminaryCutSigmas * best.sigma, o.min_inlier_threshold);
      cut2 = cut * cut;
    }
    std::size_t in = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const double r = na * sx[i] + nb * sy[i] + nc * sz[i] - ne;
      in += r * r <= cut2 ? 1 : 0;
    }
    needed = needed_iterations(static_cast<double>(in) / static_cast<double>(m), o.confidence, o.max_iterations);
  }
  return best;
}

std::string count_text(std::size_t n) { return std::to_string(n) + (n == 1 ? " finite point" : " finite points"); }

}  // namespace

Plane oriented_plane(const Vec3& normal, const Vec3& p_V) {
  Plane plane;
  plane.m = normal.normalized();
  plane.d = plane.m.dot(p_V);
  const double origin_tolerance = 1e-12 * std::max(1.0, p_V.norm());
  if (std::abs(plane.d) <= origin_tolerance) {
    plane.d = 0.0;
    // Through the origin, "towards the plane" is undefined: point down (to the bottom).
    const Vec3& m = plane.m;
    const bool flip = m.z() != 0.0 ? m.z() > 0.0 : (m.y() != 0.0 ? m.y() > 0.0 : m.x() > 0.0);
    if (flip) plane.m = -plane.m;
  } else if (plane.d < 0.0) {
    plane.m = -plane.m;
    plane.d = -plane.d;
  }
  return plane;
}

PlaneFit fit_plane(const PointCloud& cloud, const PlaneFitOptions& options) {
  check_options(options);
  Scatter all;
  const Recentred q = recentre(cloud, all);
  const std::size_t n = q.size();
  if (n < 3) throw ProcessingError("plane fit: " + count_text(n) + ", at least 3 needed");
  // The whole cloud must span a plane before any sample can.
  if (!(all.eigen.eigenvalues()(2) > 0.0))
    throw ProcessingError("plane fit: all " + count_text(n) + " coincide; no plane");
  if (!spans_plane(all)) throw ProcessingError("plane fit: all " + count_text(n) + " are collinear; no plane");

  std::mt19937_64 rng(options.seed);
  const Hypothesis best = ransac(q, options, rng);
  if (!best.found) throw ProcessingError("plane fit: no non-degenerate sample of 3 points found");

  PlaneFit fit;
  fit.points = n;
  LocalPlane plane = best.plane;
  double threshold = options.inlier_threshold;
  if (threshold <= 0.0) {
    // Rousseeuw's reweighted scale: refit on the points within 2.5 sigma of the LMedS
    // plane and take their residual standard deviation.
    const double cut = std::max(kPreliminaryCutSigmas * best.sigma, options.min_inlier_threshold);
    const Moments pre = inlier_moments(q, plane, cut);
    if (pre.count >= 3) {
      const Scatter s = scatter_of(pre);
      if (spans_plane(s)) {
        plane = plane_of(s);
        // The least-squares plane's residual sum of squares is count · lambda_min.
        const double dof = pre.count > 3 ? static_cast<double>(pre.count - 3) : 1.0;
        const double lambda_min = std::max(0.0, s.eigen.eigenvalues()(0));
        fit.noise_sigma = std::sqrt(static_cast<double>(pre.count) * lambda_min / dof);
      }
    }
    threshold = std::max(options.threshold_sigmas * fit.noise_sigma, options.min_inlier_threshold);
  }
  fit.inlier_threshold = threshold;

  for (std::size_t it = 0; it < options.refine_iterations; ++it) {
    const Moments in = inlier_moments(q, plane, threshold);
    if (in.count < 3) break;
    const Scatter s = scatter_of(in);
    if (!spans_plane(s)) {
      throw ProcessingError("plane fit: the " + std::to_string(in.count) +
                            " inliers are collinear; no plane (inlier threshold too small?)");
    }
    plane = plane_of(s);
  }

  const Moments final_in = inlier_moments(q, plane, threshold);
  fit.inliers = final_in.count;
  Vec3 mean_q = plane.e * plane.n;
  if (fit.inliers > 0) {
    fit.rms = std::sqrt(final_in.sum_r2 / static_cast<double>(fit.inliers));
    fit.max_abs_residual = final_in.max_abs_r;
    mean_q = final_in.sum / static_cast<double>(fit.inliers);
  }
  if (options.inlier_threshold > 0.0) fit.noise_sigma = fit.rms;
  // The inliers' mean need not lie exactly on a plane fitted to the previous inlier set:
  // report its foot on the plane, and anchor d there.
  mean_q -= (plane.n.dot(mean_q) - plane.e) * plane.n;
  fit.centroid = q.centroid_V + mean_q;
  fit.plane = oriented_plane(plane.n, fit.centroid);
  fit.flat = fit.rms <= options.flat_rms && fit.inlier_fraction() >= options.flat_inlier_fraction;
  return fit;
}

}  // namespace aimpath::surface
