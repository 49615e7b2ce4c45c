// The optional smoothing of the normals: a local quadratic fitted robustly around a point
// (moving least squares), whose value at the point moves it onto the surface.
// Private to src/cloud, included by normals.cpp: the definitions are in an unnamed
// namespace, so the normals are one translation unit and the fits inline into the passes
// as they did when they were one file (and a test may include this for its own copy).
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "aimpath/core/types.hpp"
#include "normals_fit.hpp"

namespace aimpath::cloud {
namespace {

constexpr int kQuadraticIterations = 2;

// Quadratic w = c0 + c1 u + c2 v + c3 u² + c4 uv + c5 v² in q's frame (n, e1, e2), fitted
// robustly over the smoothing neighbourhood: its coefficients and their covariance (from
// σ² M⁻¹ Q M⁻¹, M = Σ w x xᵀ, Q = Σ w² x xᵀ), or nullopt when the neighbourhood cannot
// carry six coefficients. c0 is the surface's offset along n at q.
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct Quadratic {
  Vec3 origin, normal, e1, e2;  // q and its frame
  Vec6 c;
  Mat6 covariance;

  // (u, v, h) of p in the frame, the monomials at (u, v).
  static Vec6 monomials(double u, double v) {
    Vec6 x;
    x << 1.0, u, v, u * u, u * v, v * v;
    return x;
  }
  // The surface's offset along normal from p, and its variance there.
  std::pair<double, double> at(const Vec3& p) const {
    const Vec3 d = p - origin;
    const Vec6 x = monomials(e1.dot(d), e2.dot(d));
    return {c.dot(x) - normal.dot(d), x.dot(covariance * x)};
  }
};

// The normal matrix and right side of a weighted least-squares quadratic from the 15
// moments Σ w u^a v^b (a + b <= 4) and the 6 Σ w h u^a v^b (a + b <= 2): 21 sums per
// neighbour instead of the 42 of the outer product.
struct QuadraticSums {
  double m[15] = {};  // 1 u v uu uv vv uuu uuv uvv vvv uuuu uuuv uuvv uvvv vvvv
  double b[6] = {};   // h, hu, hv, huu, huv, hvv
  void add(double w, double u, double v, double h) {
    const double wu = w * u, wv = w * v;
    const double wuu = wu * u, wuv = wu * v, wvv = wv * v;
    m[0] += w;
    m[1] += wu;
    m[2] += wv;
    m[3] += wuu;
    m[4] += wuv;
    m[5] += wvv;
    m[6] += wuu * u;
    m[7] += wuu * v;
    m[8] += wuv * v;
    m[9] += wvv * v;
    m[10] += wuu * u * u;
    m[11] += wuu * u * v;
    m[12] += wuu * v * v;
    m[13] += wuv * v * v;
    m[14] += wvv * v * v;
    b[0] += w * h;
    b[1] += wu * h;
    b[2] += wv * h;
    b[3] += wuu * h;
    b[4] += wuv * h;
    b[5] += wvv * h;
  }
  Mat6 matrix() const {
    // entry (i, j) is the moment of monomial i times monomial j
    static constexpr int kMoment[6][6] = {{0, 1, 2, 3, 4, 5},     {1, 3, 4, 6, 7, 8},     {2, 4, 5, 7, 8, 9},
                                          {3, 6, 7, 10, 11, 12}, {4, 7, 8, 11, 12, 13}, {5, 8, 9, 12, 13, 14}};
    Mat6 out;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) out(i, j) = m[kMoment[i][j]];
    return out;
  }
  Vec6 rhs() const { return Vec6(b); }
};

std::optional<Quadratic> fit_quadratic(const std::vector<Vec3>& points, Work& w, const Vec3& q,
                                       const Vec3& normal, double noise) {
  const std::size_t n = w.nbrs.size();
  if (n < 12) return std::nullopt;
  Quadratic quad;
  quad.origin = q;
  quad.normal = normal;
  quad.e1 = normal.unitOrthogonal();  // any in-plane frame
  quad.e2 = normal.cross(quad.e1);
  thread_local std::vector<double> u, v, h, weight;
  u.resize(n);
  v.resize(n);
  h.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3 d = points[w.nbrs[j].index] - q;
    u[j] = quad.e1.dot(d);
    v[j] = quad.e2.dot(d);
    h[j] = normal.dot(d);
  }
  weight.assign(w.spatial.begin(), w.spatial.begin() + static_cast<std::ptrdiff_t>(n));
  const double scale = std::max(noise, 1e-9);
  for (int it = 0; it <= kQuadraticIterations; ++it) {
    QuadraticSums sums;
    for (std::size_t j = 0; j < n; ++j) {
      if (weight[j] > 0.0) sums.add(weight[j], u[j], v[j], h[j]);
    }
    const Eigen::LDLT<Mat6> ldlt(sums.matrix());
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return std::nullopt;
    const Vec6 c = ldlt.solve(sums.rhs());
    if (!c.allFinite()) return std::nullopt;
    if (it == kQuadraticIterations) {
      QuadraticSums squared;  // Q = Σ w² x xᵀ
      for (std::size_t j = 0; j < n; ++j) {
        if (weight[j] > 0.0) squared.add(weight[j] * weight[j], u[j], v[j], 0.0);
      }
      const Mat6 inverse = ldlt.solve(Mat6::Identity());
      quad.c = c;
      quad.covariance = noise * noise * (inverse * squared.matrix() * inverse);
      return quad;
    }
    const double limit = kTukey * scale;
    for (std::size_t j = 0; j < n; ++j) {
      const double t = (h[j] - (c[0] + c[1] * u[j] + c[2] * v[j] + c[3] * u[j] * u[j] + c[4] * u[j] * v[j] +
                                c[5] * v[j] * v[j])) / limit;
      weight[j] = std::abs(t) < 1.0 ? w.spatial[j] * (1.0 - t * t) * (1.0 - t * t) : 0.0;
    }
  }
  return std::nullopt;
}

// The projection of q onto its own quadratic: c0 and its 1σ.
struct Projection {
  double offset = 0.0;
  double sigma = 0.0;
};
std::optional<Projection> quadratic(const std::vector<Vec3>& points, Work& w, const Vec3& q,
                                    const Fit& fit, double noise) {
  const std::optional<Quadratic> quad = fit_quadratic(points, w, q, fit.normal, noise);
  if (!quad) return std::nullopt;
  return Projection{quad->c[0], std::sqrt(std::max(0.0, quad->covariance(0, 0)))};
}

}  // namespace
}  // namespace aimpath::cloud
