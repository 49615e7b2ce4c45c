// Smoothing of the planned tool path (paper §6): a cubic parametric B-spline through the
// trajectory points with a bounded deviation from the planned polyline, and the tool's
// orientation interpolated continuously along it (no jumps at triangle edges).
#pragma once

#include <Eigen/Geometry>

#include <cstddef>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/motion/bspline.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::motion {

/// The finest smoothing tolerance accepted, metres: points closer than this are merged as
/// one, so no finer bound has a meaning.
inline constexpr double kMinTolerance = 1e-6;

struct SmoothOptions {
  double tolerance = 2e-3;   // metres: bound on the distance between spline and polyline
  int max_refinements = 60;  // knot-insertion rounds before giving up
};

/// A tool pose on the smoothed path (Paul's n-o-a, columns of R_VT = [n o a]).
struct PathPose {
  Vec3 p = Vec3::Zero();  // p_VT
  Vec3 a = Vec3::UnitZ() * -1.0;
  Vec3 n = Vec3::UnitX();
  Vec3 o = Vec3::UnitY() * -1.0;
  Vec3 dp_du = Vec3::Zero();    // C'(u)
  Vec3 d2p_du2 = Vec3::Zero();  // C''(u)
};

/// The smoothed path: position spline C(u) (3-D, u ≈ arc length in metres) and an
/// orientation spline (6-D: the planned a and n, each renormalised on evaluation) on the
/// same knots. Only a is taken from it: n is the direction of travel C'(u) ⟂ a, so the
/// planned n (which swings fast on tight curves) cannot disturb a — fitting whole frames
/// as quaternions would average frames turned far apart about a and lose a. A
/// single-point path has u_max() == 0 and no spline.
struct SmoothPath {
  BSpline position;
  BSpline orientation;
  Vec3 single_p = Vec3::Zero();  // the point of a single-point path
  Eigen::Quaterniond single_q = Eigen::Quaterniond::Identity();
  bool single = false;
  double tolerance = 0.0;               // metres, the bound it was fitted to
  double max_deviation = 0.0;           // metres, polyline ↔ spline (an upper bound)
  double max_approach_deviation = 0.0;  // radians, planned a vs smoothed a at the points
  std::size_t points_used = 0;          // distinct points after removing duplicates
  std::size_t duplicates_removed = 0;

  double u_max() const { return single ? 0.0 : position.u_max(); }

  /// The pose at u (clamped into [0, u_max()]): a from the orientation spline; n = C'(u)
  /// made orthogonal to a (the direction of travel), or the spline's n where C' is parallel
  /// to a; o = a × n.
  PathPose evaluate(double u) const;
};

/// Fits the smoothed path to trajectory.points (p, a, n). Consecutive points closer than
/// 1 µm are merged (duplicates, zero-length segments); a path returning to its start is
/// fitted like any other. The bound is checked on the data points and at three places in
/// every polyline segment (distance to that segment, an upper bound of the distance to the
/// polyline); knots are inserted, and the polyline subdivided where a knot span holds too
/// few points, until it holds. Throws InputError for an empty trajectory, non-finite or
/// non-unit values (point index 0-based), a tolerance not finite or below kMinTolerance;
/// ProcessingError if the bound is not met after options.max_refinements rounds or within
/// 200000 knots.
SmoothPath smooth_path(const path::Trajectory& trajectory, const SmoothOptions& options = {});

/// The rotation R_VT = [n o a] of a trajectory point as a quaternion.
Eigen::Quaterniond frame_quaternion(const Vec3& n, const Vec3& o, const Vec3& a);

}  // namespace aimpath::motion
