// Private helpers shared by the meshers: option checks with one-line messages.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/surface/mesh_ops.hpp"

namespace aimpath::surface::detail {

/// Shortest readable form of an option value ("-1", "0.25", "nan") for messages.
inline std::string format_number(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

/// Throws InputError "<name>: must be > 0, got <value>" unless value is finite and > 0.
inline void require_positive(const char* name, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw InputError(std::string(name) + ": must be > 0, got " + format_number(value));
  }
}

inline void require_positive(const char* name, const std::optional<double>& value) {
  if (value) require_positive(name, *value);
}

/// is_degenerate_triangle for finite corners given as edge vectors ab, ac, bc and the
/// normal ab × ac, without its square root (the meshers' inner loops).
inline bool degenerate_by_edges(const Vec3& ab, const Vec3& ac, const Vec3& bc, const Vec3& normal) {
  const double longest2 = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  return !(normal.squaredNorm() > kDegenerateRelativeArea * kDegenerateRelativeArea * longest2 * longest2);
}

}  // namespace aimpath::surface::detail
