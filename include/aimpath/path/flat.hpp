// The flat mode (paper §3): straight moves between targets on the fitted bottom plane.
#pragma once

#include <span>

#include "aimpath/core/types.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

struct FlatOptions {
  double step = 0.0;  // metres between points inside a segment; 0 = targets only
};

/// Trajectory through targets A_1…A_s (each projected orthogonally onto the plane) with
/// a = m, n ∥ A_iA_{i+1}, o = a × n (§3). With step > 0 each segment is densified to points
/// every `step` metres (the last interval shorter), its end points kept exactly; the shared
/// A_{i+1} appears once, with segment i + 1 (the last point keeps segment s − 2).
/// Throws InputError for fewer than 2 targets, non-finite targets, a non-unit m or a
/// negative / non-finite step, and before allocating for more than kMaxTrajectoryPoints
/// points (a step far too small for the path); ProcessingError "segment i: targets i and i+1 coincide".
Trajectory plan_flat(const Plane& plane, std::span<const Vec3> targets_V,
                     const FlatOptions& options = {});

}  // namespace aimpath::path
