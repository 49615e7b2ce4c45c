// A transit: a joint-space motion from one joint state to another (from where the arm is,
// or its stow pose, to the start of the work; and back), clear of the hull and the surface
// by the clearance margin and of the arm's own links by the self-clearance margin, within the joint position limits, timed within the joints'
// velocity and acceleration limits. The straight joint-space line when it is free; else
// OMPL 1.5's RRT-Connect (Kuffner & LaValle 2000) with shortcutting (OMPL's
// PathSimplifier: vertex reduction and random shortcuts), seeded so the same request
// gives the same transit. Each straight segment between waypoints is checked at states
// no point of a link moves more than max_step apart, then the timed samples again
// (check_motion).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/collision/checker.hpp"
#include "aimpath/collision/motion_check.hpp"

namespace aimpath::collision {

struct TransitOptions {
  double max_plan_time = 1.0;      // s of wall clock for the search (the planner's bound), > 0
  int simplify_rounds = 5;         // rounds of vertex reduction and shortcuts (fewer when one changes nothing), >= 0
  std::uint32_t seed = 1;          // every random draw of the search and the shortcuts
  double max_step = 0.005;         // m: as MotionCheckOptions::max_step, on the segments
  double rate = 100.0;             // Hz: the timed samples
  // The joints' velocity and acceleration limits used at this fraction: the samples'
  // finite differences stay inside the full limits. In (0, 1].
  double limit_fraction = 0.95;
};

struct Transit {
  std::vector<Eigen::VectorXd> waypoints;  // from q_from to q_to; straight segments between
  std::vector<arm::JointSample> samples;   // t from 0 at options.rate (and the end time), q, q̇, q̈
  double duration = 0.0;                   // s
  bool direct = false;                     // the straight line was free: no search
  double planning_seconds = 0.0;           // wall clock of the whole plan
  MotionCheck check;                       // of the timed samples, all in the transit phase
};

/// Plans and times a transit from q_from to q_to (dof() each), rest to rest: each segment
/// between waypoints a synchronised trapezoid in every joint. The same request gives the same
/// transit when the search ends within max_plan_time (shortcutting is bounded by rounds, not
/// time, so a loaded machine does not change it). Throws InputError when a q
/// has the wrong size, is not finite or is outside the position limits, or an option is
/// out of range; ProcessingError naming the link and what it hits when q_from or q_to is
/// closer than the margin, or when no path is found within max_plan_time, or the timed
/// samples fail the check.
Transit plan_transit(const Checker& checker, const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to,
                     const TransitOptions& options = {});

/// The stow pose of the paper's arm at arm::default_mount() (rad): folded under the hull,
/// the upper arm pointing aft 30° below horizontal, the forearm and the tool forward under
/// it, (0, −150°, 150°, 0, 0): its lowest point 0.4 m below the hull's underside
/// (z = −1.15 m in V), inside the hull's length.
Eigen::VectorXd paper_arm_stow();

}  // namespace aimpath::collision
