// Cubic parametric B-spline curves in R^D (clamped, open knot vector) and their
// least-squares fit to data: the paper's third-order parametric B-spline (§6).
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace aimpath::motion {

/// C(u) = Σ_i N_{i,3}(u) P_i on u ∈ [knots.front(), knots.back()]. knots has
/// control.rows() + 4 entries, non-decreasing, the first four and the last four equal
/// (clamped: C passes through the first and last control point). control is K×D, K >= 4.
struct BSpline {
  std::vector<double> knots;
  Eigen::MatrixXd control;  // K×D, one control point per row

  double u_min() const { return knots.front(); }
  double u_max() const { return knots.back(); }
  int dimension() const { return static_cast<int>(control.cols()); }

  /// The d-th derivative (d = 0, 1, 2) of C at u (u is clamped into [u_min, u_max]).
  Eigen::VectorXd evaluate(double u, int d = 0) const;
  /// C, C' and C'' at u in one pass (rows of the 3×D result).
  Eigen::Matrix<double, 3, Eigen::Dynamic> evaluate_all(double u) const;
  /// Without allocating: derivatives 0..max_order (<= 2) at u into out, D values per
  /// order (out holds (max_order + 1)·D doubles).
  void evaluate_into(double u, int max_order, double* out) const;
};

/// The clamped cubic knot vector on [u0, u1] with the given interior knots (strictly
/// inside (u0, u1), increasing).
std::vector<double> clamped_knots(double u0, double u1, const std::vector<double>& interior);

/// Least-squares fit of a clamped cubic B-spline with the given knots to data rows
/// (N×D) at parameters u (N, non-decreasing, u.front() = knots.front(),
/// u.back() = knots.back()): the first and last control points are the first and last
/// data rows (the curve interpolates the ends); a small second-difference penalty keeps the
/// normal equations positive definite when a knot span holds no data. O(N + K).
/// Throws std::invalid_argument on mismatched sizes (a programming error).
BSpline fit_bspline(const std::vector<double>& u, const Eigen::MatrixXd& data,
                    const std::vector<double>& knots);

}  // namespace aimpath::motion
