// Where the vehicle should hover: the move of the vehicle (x, y, z and yaw within bounds,
// in the current vehicle frame V) from which the arm reaches every planned point, and the
// approach's standoff points, on one continuous IK branch, away from its joint limits and
// singularities, and collision-free where a check is given. The search is deterministic
// and bounded: a coarse grid over the bounds on a subsample of the points, then a pattern
// search (compass search with halving steps) on all of them from the best grid nodes.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <string>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/reach.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::arm {

/// Half-widths of the search box around the current pose: the move's x, y, z in [−x, x]
/// etc. (m) and its yaw in [−yaw, yaw] (rad); 0 keeps that coordinate fixed.
struct PlaceBounds {
  double x = 1.0, y = 0.5, z = 0.3;
  double yaw = 30.0 * M_PI / 180.0;
};

/// The collision hook: true when the arm at joints q, mounted on the vehicle moved by
/// X_VVm (the moved vehicle frame Vm in the current one), touches nothing; point is the
/// index of the planned point (−1 / N for the approach's and the retreat's standoff).
using PlaceCollisionCheck = std::function<bool(const Iso3& X_VVm, const Eigen::VectorXd& q, long point)>;

/// The whole motion's check: the operation from the vehicle moved by X_VVm (the path
/// smoothed, timed and solved with its approach and retreat, validated and collision
/// checked between the points too). Returns "" when it passes, else one line saying what
/// fails first.
using PlaceMotionCheck = std::function<std::string(const Iso3& X_VVm)>;

struct PlaceOptions {
  PlaceBounds bounds;
  // Singularity margin: the smallest singular value of the task Jacobian (position rows in
  // m/rad, approach rows ⟂ a in rad/rad; the full angular rows for six joints or more) at
  // every point at least this.
  double min_manipulability = 0.05;
  // Joint-limit margin: every revolute joint at least this far inside its limits (rad), a
  // prismatic joint at least 5 % of its range.
  double limit_margin = 5.0 * M_PI / 180.0;
  double standoff = 0.05;  // m: p − standoff·a at the first and the last point are reached too
  IkOptions ik;
  PlaceCollisionCheck collision_free;  // empty: collisions not checked
  // The pose the point-wise search picks is verified by this (empty: not verified); when it
  // fails, the next-best pose meeting every point-wise margin, at most kPlaceMaxVerified.
  PlaceMotionCheck verify;
};

/// The most poses find_place hands to PlaceOptions::verify.
inline constexpr std::size_t kPlaceMaxVerified = 6;

/// The search's answer.
struct PlaceResult {
  bool found = false;     // every point reached with both margins (and no collision when checked)
  Vec3 move_xyz = Vec3::Zero();  // m, the vehicle's origin moved to this point of V
  double move_yaw = 0.0;         // rad, then turned by this about V's z axis
  Iso3 X_VVm = Iso3::Identity(); // the moved vehicle in V: translation move_xyz, rotation Rz(move_yaw)
  ReachReport reach;             // check_reach of the planned points from the moved vehicle
  std::size_t reachable_before = 0;  // from the current pose (check_reach)
  bool standoff_reached = false;     // both standoff points, on the branch
  double min_manipulability = 0.0;   // over the points, at the moved pose
  double min_limit_margin = 0.0;     // rad, revolute joints (prismatic: m)
  std::size_t worst_point = 0;       // where the margin is smallest (index into the planned points)
  bool collisions_checked = false;
  std::size_t evaluations = 0;       // candidate poses tried
  // The whole motion's check (PlaceOptions::verify): asked of how many poses, whether the
  // answer's passed, and what failed first for the best pose when none passed ("" else).
  std::size_t verified_candidates = 0;
  bool verified = false;
  std::string verification;
};

/// The task Jacobian's smallest singular value at q (see PlaceOptions::min_manipulability).
double manipulability(const ArmModel& model, const Iso3& X_VB, const Eigen::VectorXd& q);

/// Searches the move (see the header comment). At most 5⁴ grid nodes and 3 × 60 pattern
/// steps of 8 neighbours. Every pose is judged by following the targets in order (the
/// first by the global solve nearest home — in the pattern search from its neighbour's
/// joints —, the rest each from the one before, as the joint trajectory is solved); the
/// answer is judged again from home. Of the poses meeting everything, a small move wins;
/// without any, the best found (fewest points missed, then the smallest misses, then the
/// largest margin) with found false. The collision hook is asked at every pose judged,
/// for every solved target.
/// Throws InputError for an empty trajectory or a bound, margin or standoff not finite
/// and >= 0.
/// With options.verify, the poses meeting everything point-wise are verified, at most
/// kPlaceMaxVerified of them: the pattern searches' answers by cost (the search's pick
/// first), then the best 64 grid nodes by their coarse cost (spread over the bounds). The
/// first that passes is the answer; when none does, the first verified, with found false
/// and its verdict in verification.
PlaceResult find_place(const ArmModel& model, const Iso3& X_VB, const path::Trajectory& trajectory,
                       const PlaceOptions& options = {});

/// The trajectory as seen from the vehicle moved by X_VVm: every point's p, a, n, o and the
/// targets mapped by X_VmV = X_VVm⁻¹ (s, segments, triangles unchanged).
path::Trajectory moved_trajectory(const path::Trajectory& trajectory, const Iso3& X_VVm);

}  // namespace aimpath::arm
