#include "aimpath/path/flat.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::path {
namespace {

// |m| may carry rounding from a fit; more than this is not a unit normal (Eq. 1).
constexpr double kUnitTolerance = 1e-9;

// Targets closer than this on the plane (metres) define no direction of travel.
constexpr double kCoincident = 1e-12;

}  // namespace

Trajectory plan_flat(const Plane& plane, std::span<const Vec3> targets_V,
                     const FlatOptions& options) {
  if (targets_V.size() < 2) {
    throw InputError("flat: expected at least 2 targets, found " +
                     std::to_string(targets_V.size()));
  }
  if (!plane.m.allFinite() || !std::isfinite(plane.d) ||
      std::abs(plane.m.norm() - 1.0) > kUnitTolerance) {
    throw InputError("flat: plane normal m must be unit and finite (|m| = " +
                     std::to_string(plane.m.norm()) + ")");
  }
  if (!std::isfinite(options.step) || options.step < 0.0) {
    throw InputError("flat: step must be >= 0 and finite, found " + std::to_string(options.step));
  }
  Trajectory trajectory;
  trajectory.mode = Mode::kFlat;
  trajectory.targets.reserve(targets_V.size());
  for (std::size_t i = 0; i < targets_V.size(); ++i) {
    if (!targets_V[i].allFinite()) {
      throw InputError("flat: target " + std::to_string(i + 1) + " is not finite");
    }
    // orthogonal projection onto the plane, so every tool point satisfies Eq. 1
    trajectory.targets.push_back(targets_V[i] - plane.signed_distance(targets_V[i]) * plane.m);
  }

  const Vec3& a = plane.m;
  const auto& A = trajectory.targets;
  auto& points = trajectory.points;
  // The size of the result before any of it is made: a step of 1e-7 m (or 1e-308) must be
  // refused, not allocated (or, overflowing the count, silently ignored).
  double estimate = 1.0;
  for (std::size_t i = 0; i + 1 < A.size(); ++i)
    estimate += options.step > 0.0 ? std::max(1.0, std::ceil((A[i + 1] - A[i]).norm() / options.step)) : 1.0;
  if (options.step > 0.0) {
    char what[96];
    std::snprintf(what, sizeof what, "flat: step %.3g m over %zu targets", options.step, A.size());
    check_point_count(estimate, what, "give a larger step");
  } else {
    check_point_count(estimate, "flat: " + std::to_string(A.size()) + " targets", "give fewer targets");
  }
  points.reserve(static_cast<std::size_t>(estimate));
  for (std::size_t i = 0; i + 1 < A.size(); ++i) {
    const Vec3 chord = A[i + 1] - A[i];
    const double length = chord.norm();
    if (!(length > kCoincident)) {
      throw ProcessingError("flat: segment " + std::to_string(i + 1) + ": targets " +
                            std::to_string(i + 1) + " and " + std::to_string(i + 2) +
                            " coincide on the plane");
    }
    const Vec3 n = chord / length;
    const std::size_t intervals =
        options.step > 0.0 ? static_cast<std::size_t>(std::ceil(length / options.step - 1e-9))
                           : 1;
    for (std::size_t k = 0; k < std::max<std::size_t>(intervals, 1); ++k) {
      TrajectoryPoint pt;
      const double along = std::min(static_cast<double>(k) * options.step, length);
      pt.p = k == 0 ? A[i] : Vec3(A[i] + along * n);
      pt.a = a;
      pt.n = n;
      pt.o = a.cross(n);
      pt.segment = static_cast<int>(i);
      points.push_back(pt);
    }
  }
  TrajectoryPoint last = points.back();
  last.p = A.back();
  points.push_back(last);

  double s = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (k > 0) s += (points[k].p - points[k - 1].p).norm();
    points[k].s = s;
  }
  return trajectory;
}

}  // namespace aimpath::path
