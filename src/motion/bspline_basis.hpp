// Cubic B-spline basis functions (The NURBS Book, A2.1–A2.3). Private to the motion stage.
#pragma once

#include <array>
#include <vector>

namespace aimpath::motion::detail {

using Basis = std::array<std::array<double, 4>, 3>;  // [derivative][j], j = 0..3

/// The span s (3 <= s <= K-1) with knots[s] <= u < knots[s+1] (the last span at u_max).
int find_span(const std::vector<double>& knots, double u);
/// N_{s-3+j,3}(u) and its first two derivatives.
void basis_derivatives(const std::vector<double>& knots, int span, double u, Basis& out);
/// N_{s-3+j,3}(u) only.
void basis_values(const std::vector<double>& knots, int span, double u, std::array<double, 4>& N);

}  // namespace aimpath::motion::detail
