// The optional smoothing of the normals: a local quadratic fitted robustly around a point
// (moving least squares), whose value at the point moves it onto the surface.
// Private to src/cloud, included by normals.cpp: the definitions are in an unnamed
// namespace, so the normals are one translation unit and the fits inline into the passes
// as they did when they were one file (and a test may include this for its own copy).
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <Eigen/Cholesky>

#include "aimpath/core/types.hpp"
#include "normals_fit.hpp"

namespace aimpath::cloud {
namespace {

constexpr int kQuadraticIterations = 2;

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
}  // namespace aimpath::cloud
