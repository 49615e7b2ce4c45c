// JOINTS.json ("aimpath.joints/1"), the arm's program signals, and its CSV; the reach
// report. Layout in docs/formats.md:
//   {"format": "aimpath.joints/1", "arm": name, "mount": {"xyz": [3], "rpy_deg": [3]},
//    "joints": [{"name", "type", "lower", "upper", "velocity", "acceleration", "effort"}],
//    "task": "position+approach" | "pose", "slow_down_factor": k, "speed": V,
//    "max_position_error_m", "max_approach_error_deg", "max_roll_residual_deg",
//    "samples": [{"t", "q": [n], "qd": [n], "qdd": [n], "position_error_m",
//                 "approach_error_deg", "roll_residual_deg"[, "p": [3], "a": [3], "n": [3]],
//                 "phase": "transit" | "approach" | "path" | "retreat"}, …]}
//   (p, a, n: the tool pose the sample was solved for, when JointSample::target holds it)
#pragma once

#include <string>

#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/place.hpp"
#include "aimpath/arm/reach.hpp"

namespace aimpath::arm {

/// Header line of the mount in files: xyz (m) and URDF roll-pitch-yaw (deg) of X_VB.
struct MountRecord {
  Vec3 xyz = Vec3::Zero();
  Vec3 rpy_deg = Vec3::Zero();
};
MountRecord mount_record(const Iso3& X_VB);

/// JOINTS.json text. Throws ProcessingError naming the sample if a value is not finite.
std::string joints_to_json(const ArmModel& model, const Iso3& X_VB, const JointTrajectory& trajectory,
                           double slow_down_factor, double speed);

/// CSV: t, then q_<name>, qd_<name>, qdd_<name> for each joint, position_error_m,
/// approach_error_deg, roll_residual_deg, phase. Throws as joints_to_json.
std::string joints_to_csv(const JointTrajectory& trajectory);

/// The reach report: {"format": "aimpath.reach/1", "arm", "mount", "points": N,
/// "reachable": R, "max_miss_m", "first_unreachable": i | null,
/// "per_point": [{"index", "reachable", "status", "miss_m", "approach_error_deg", "q": [n]}]}.
/// With place, also "place": {"found", "move": {"frame": "vehicle", "xyz": [3] (m),
/// "yaw_deg"}, "reachable", "standoff_reached", "min_manipulability", "min_limit_margin_deg",
/// "worst_point", "collisions_checked", "evaluations"} (reachable from the moved vehicle).
std::string reach_to_json(const ArmModel& model, const Iso3& X_VB, const ReachReport& report,
                          const PlaceResult* place = nullptr);

/// CSV of the reach report: index,reachable,status,miss_m,approach_error_deg.
std::string reach_to_csv(const ReachReport& report);

}  // namespace aimpath::arm
