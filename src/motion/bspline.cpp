#include "aimpath/motion/bspline.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "bspline_basis.hpp"

namespace aimpath::motion {

namespace detail {

int find_span(const std::vector<double>& knots, double u) {
  const int n = static_cast<int>(knots.size()) - 5;  // index of the last control point
  if (u >= knots[n + 1]) return n;
  if (u <= knots[3]) return 3;
  // Largest span with knots[span] <= u < knots[span + 1].
  const auto it = std::upper_bound(knots.begin() + 3, knots.begin() + n + 2, u);
  return static_cast<int>(it - knots.begin()) - 1;
}

// The NURBS Book, algorithm A2.3, for degree 3 and derivatives up to 2.
void basis_derivatives(const std::vector<double>& U, int span, double u, Basis& out) {
  constexpr int p = 3;
  double ndu[p + 1][p + 1];
  double left[p + 1], right[p + 1];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = u - U[span + 1 - j];
    right[j] = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];
      const double temp = ndu[j][r] == 0.0 ? 0.0 : ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  for (int j = 0; j <= p; ++j) out[0][j] = ndu[j][p];
  double a[2][p + 1];
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= 2; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a[s2][0] = ndu[pk + 1][rk] == 0.0 ? 0.0 : a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = (r - 1 <= pk) ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2][j] = ndu[pk + 1][rk + j] == 0.0 ? 0.0 : (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = ndu[pk + 1][r] == 0.0 ? 0.0 : -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      out[k][r] = d;
      std::swap(s1, s2);
    }
  }
  out[1][0] *= p; out[1][1] *= p; out[1][2] *= p; out[1][3] *= p;
  for (int j = 0; j <= p; ++j) out[2][j] *= p * (p - 1);
}

void basis_values(const std::vector<double>& U, int span, double u, std::array<double, 4>& N) {
  double left[4], right[4];
  N[0] = 1.0;
  for (int j = 1; j <= 3; ++j) {
    left[j] = u - U[span + 1 - j];
    right[j] = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      const double den = right[r + 1] + left[j - r];
      const double temp = den == 0.0 ? 0.0 : N[r] / den;
      N[r] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    N[j] = saved;
  }
}

}  // namespace detail

Eigen::Matrix<double, 3, Eigen::Dynamic> BSpline::evaluate_all(double u) const {
  u = std::clamp(u, u_min(), u_max());
  const int span = detail::find_span(knots, u);
  detail::Basis b;
  detail::basis_derivatives(knots, span, u, b);
  Eigen::Matrix<double, 3, Eigen::Dynamic> out = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, control.cols());
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j) out.row(k) += b[k][j] * control.row(span - 3 + j);
  return out;
}

void BSpline::evaluate_into(double u, int max_order, double* out) const {
  u = std::clamp(u, u_min(), u_max());
  const int span = detail::find_span(knots, u);
  const int D = static_cast<int>(control.cols());
  max_order = std::clamp(max_order, 0, 2);
  for (int k = 0; k < (max_order + 1) * D; ++k) out[k] = 0.0;
  if (max_order == 0) {
    std::array<double, 4> N;
    detail::basis_values(knots, span, u, N);
    for (int j = 0; j < 4; ++j)
      for (int c = 0; c < D; ++c) out[c] += N[j] * control(span - 3 + j, c);
    return;
  }
  detail::Basis b;
  detail::basis_derivatives(knots, span, u, b);
  for (int k = 0; k <= max_order; ++k)
    for (int j = 0; j < 4; ++j)
      for (int c = 0; c < D; ++c) out[k * D + c] += b[k][j] * control(span - 3 + j, c);
}

Eigen::VectorXd BSpline::evaluate(double u, int d) const {
  if (d == 0) {
    u = std::clamp(u, u_min(), u_max());
    const int span = detail::find_span(knots, u);
    std::array<double, 4> N;
    detail::basis_values(knots, span, u, N);
    Eigen::VectorXd out = Eigen::VectorXd::Zero(control.cols());
    for (int j = 0; j < 4; ++j) out += N[j] * control.row(span - 3 + j).transpose();
    return out;
  }
  return evaluate_all(u).row(std::clamp(d, 0, 2)).transpose();
}

std::vector<double> clamped_knots(double u0, double u1, const std::vector<double>& interior) {
  std::vector<double> knots;
  knots.reserve(interior.size() + 8);
  for (int i = 0; i < 4; ++i) knots.push_back(u0);
  for (double k : interior) knots.push_back(k);
  for (int i = 0; i < 4; ++i) knots.push_back(u1);
  return knots;
}

namespace {

// Symmetric positive definite banded matrix, half-bandwidth 3: band(i, k) = A(i, i - k).
struct Banded {
  int n = 0;
  std::vector<std::array<double, 4>> band;
  explicit Banded(int size) : n(size), band(size, std::array<double, 4>{0, 0, 0, 0}) {}
  void add(int i, int j, double v) {  // i >= j, i - j <= 3
    band[i][i - j] += v;
  }
  // In-place Cholesky A = L Lᵀ; returns false if not positive definite.
  bool factor() {
    for (int i = 0; i < n; ++i) {
      for (int k = 3; k >= 0; --k) {
        const int j = i - k;
        if (j < 0) continue;
        double sum = band[i][k];
        for (int m = std::max(0, i - 3); m < j; ++m) sum -= band[i][i - m] * band[j][j - m];
        if (k == 0) {
          if (!(sum > 0.0)) return false;
          band[i][0] = std::sqrt(sum);
        } else {
          band[i][k] = sum / band[j][0];
        }
      }
    }
    return true;
  }
  void solve(Eigen::MatrixXd& b) const {  // b: n×D, overwritten by the solution
    for (int i = 0; i < n; ++i) {
      for (int m = std::max(0, i - 3); m < i; ++m) b.row(i) -= band[i][i - m] * b.row(m);
      b.row(i) /= band[i][0];
    }
    for (int i = n - 1; i >= 0; --i) {
      for (int m = i + 1; m <= std::min(n - 1, i + 3); ++m) b.row(i) -= band[m][m - i] * b.row(m);
      b.row(i) /= band[i][0];
    }
  }
};

}  // namespace

BSpline fit_bspline(const std::vector<double>& u, const Eigen::MatrixXd& data,
                    const std::vector<double>& knots) {
  const int N = static_cast<int>(u.size());
  const int D = static_cast<int>(data.cols());
  const int K = static_cast<int>(knots.size()) - 4;
  if (N < 2 || data.rows() != N || K < 4) throw std::invalid_argument("fit_bspline: sizes");
  BSpline spline;
  spline.knots = knots;
  spline.control = Eigen::MatrixXd::Zero(K, D);
  spline.control.row(0) = data.row(0);
  spline.control.row(K - 1) = data.row(N - 1);
  // Unknowns: control points 1 .. K-2.
  const int n = K - 2;
  Banded A(n);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, D);
  std::array<double, 4> Nb;
  for (int i = 0; i < N; ++i) {
    const double ui = std::clamp(u[i], spline.u_min(), spline.u_max());
    const int span = detail::find_span(knots, ui);
    detail::basis_values(knots, span, ui, Nb);
    Eigen::RowVectorXd r = data.row(i);
    for (int a = 0; a < 4; ++a) {
      const int ca = span - 3 + a;  // control index
      if (ca == 0) r -= Nb[a] * spline.control.row(0);
      if (ca == K - 1) r -= Nb[a] * spline.control.row(K - 1);
    }
    for (int a = 0; a < 4; ++a) {
      const int ia = span - 3 + a - 1;  // unknown index
      if (ia < 0 || ia >= n) continue;
      rhs.row(ia) += Nb[a] * r;
      for (int b = 0; b <= a; ++b) {
        const int ib = span - 3 + b - 1;
        if (ib < 0 || ib >= n) continue;
        A.add(ia, ib, Nb[a] * Nb[b]);
      }
    }
  }
  // Second-difference penalty λ Σ |P_{k-1} - 2 P_k + P_{k+1}|² over all control points,
  // tiny next to the data terms (about N/K per unknown): it only fixes the null space.
  const double lambda = 1e-9 * std::max(1.0, double(N) / K);
  for (int k = 1; k + 1 < K; ++k) {
    const int idx[3] = {k - 2, k - 1, k};  // unknown indices of P_{k-1}, P_k, P_{k+1}
    const double w[3] = {1.0, -2.0, 1.0};
    for (int a = 0; a < 3; ++a) {
      if (idx[a] < 0 || idx[a] >= n) {
        continue;
      }
      for (int b = 0; b < 3; ++b) {
        const double v = lambda * w[a] * w[b];
        if (idx[b] < 0 || idx[b] >= n) {
          // Known control point: moves to the right-hand side.
          const int c = idx[b] < 0 ? 0 : K - 1;
          rhs.row(idx[a]) -= v * spline.control.row(c);
        } else if (idx[b] <= idx[a]) {
          A.add(idx[a], idx[b], v);
        }
      }
    }
  }
  if (n > 0) {
    for (int i = 0; i < n; ++i) A.band[i][0] += 1e-15;  // guard exact zero pivots
    if (!A.factor()) throw std::invalid_argument("fit_bspline: singular normal equations");
    A.solve(rhs);
    spline.control.middleRows(1, n) = rhs;
  }
  return spline;
}

}  // namespace aimpath::motion
