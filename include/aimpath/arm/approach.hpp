// Approach and retreat: the tool comes down onto the path's first point along its approach
// axis a, from a standoff, and backs off the same way from the last point, with a held
// fixed (perpendicular to the surface, as on the path) and from rest to rest. Both are
// timed and IK-solved like the path and joined to it in one motion whose samples name
// their phase.
#pragma once

#include <Eigen/Core>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/time_optimal.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::arm {

struct ApproachOptions {
  double standoff = 0.05;  // m along a before the first point and after the last; 0 = none
  double speed = 0.0;      // m/s along a; 0 = the path's tool speed; at most that speed
};

/// A tool motion and its joint motion, sample for sample (same count, same t).
struct ToolJointMotion {
  motion::TimedTrajectory timed;
  JointTrajectory joints;
};

/// The straight line of the approach onto pose (retreat false: from pose.p − standoff·a to
/// pose.p) or of the retreat from it (to pose.p − standoff·a), with pose's a and n all
/// along: a smoothed path of two points. Precondition: standoff > 0, pose's a and n unit.
motion::SmoothPath approach_line(const motion::TimedSample& pose, double standoff, bool retreat);

/// The path's motion (timed path and its joints, sample for sample, at rest at both ends)
/// with the approach before it and the retreat after it. Each is timed at options.speed
/// (else the path's speed) and the path's acceleration and rate: time-optimal under the
/// joint limits (arm::time_optimal with timing's joint_margin, and timing's jerk) when
/// joint_limits is set, else motion::time_path with the path's jerk limit; and solved on the path's branch (seeded by the path's first
/// and last joints). The junctions fall on the controller's grid: the next part starts at
/// the first multiple of 1/rate at or after the previous part's end (the arm waits at
/// rest in between, under one sample), where a part's end closer than half a sample to
/// the grid is moved onto it. Samples carry their phase; t and s run on across the parts
/// (s the tool's arc length from the motion's start); q̇, q̈ are differentiated anew over
/// the whole. Unsolved samples keep their status (validate() reports them). standoff 0
/// returns the path's motion unchanged.
/// Throws InputError if standoff is not finite and >= 0, speed not finite and >= 0 or
/// above the path's speed, or the path motion is empty or its parts' sizes differ.
ToolJointMotion with_approach_and_retreat(const ArmModel& model, const Iso3& X_VB, const ToolJointMotion& path,
                                          const ApproachOptions& options, bool joint_limits,
                                          const TimeOptimalOptions& timing = {});

}  // namespace aimpath::arm
