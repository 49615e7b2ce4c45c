// The robust plane fit at a point (the header normals.hpp gives the method): its scratch,
// the weighted sums two neighbours at a time, Tukey's reweighting and the fit's statistics.
// Private to src/cloud, included by normals.cpp: the definitions are in an unnamed
// namespace, so the normals are one translation unit and the fits inline into the passes
// as they did when they were one file (and a test may include this for its own copy).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <Eigen/Eigenvalues>

#include "aimpath/cloud/knn.hpp"
#include "aimpath/core/default_init_allocator.hpp"
#include "aimpath/core/types.hpp"

namespace aimpath::cloud {
namespace {

constexpr double kTukey = 4.685;         // 95 % efficiency at Gaussian noise
constexpr double kMadToSigma = 1.4826;   // median |e| of N(0, σ) is σ / 1.4826
constexpr int kRobustIterations = 3;
// A reweighting step that turns the normal by less than this (radians) and changes the
// scale by less than this fraction ends the iterations early.
constexpr double kConvergedTurn = 1e-3;
constexpr double kConvergedScale = 0.02;
// Tukey-weighted residuals of N(0, σ) have RMS 0.910 σ (numerical integral at 4.685):
// the noise estimate is divided by it.
constexpr double kTukeyRms = 0.910;

// A plane fit at a point. The default constructor leaves it uninitialized, so that the
// per-point array of fits is first touched by the threads that fill it (a serial
// zero-fill would first touch every page on one thread); none() is the fit that failed.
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

double spatial_weight(double d_sq, double r_sq) { return std::max(0.0, 1.0 - d_sq / r_sq); }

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

}  // namespace
}  // namespace aimpath::cloud
