// The operator's check before execution: which planned points the arm can reach from
// where the vehicle is, and by how much it misses the others.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "aimpath/arm/ik.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::arm {

struct ReachPoint {
  bool reachable = false;
  IkStatus status = IkStatus::kUnreachable;
  double miss_distance = 0.0;   // m: the best tool position's distance from the point (≈ 0 if reachable)
  double approach_error = 0.0;  // rad
  double roll_residual = 0.0;   // rad
  Eigen::VectorXd q;            // the best joints found
};

struct ReachReport {
  std::vector<ReachPoint> points;  // one per trajectory point
  std::size_t reachable = 0;
  double max_miss = 0.0;           // m
  std::size_t first_unreachable = 0;  // == points.size() when all are reachable
};

/// IK for every planned point (p, a, n): seeded by the previous reachable point, the global
/// solve where that fails. Unreachable points are values, not exceptions.
ReachReport check_reach(const ArmModel& model, const Iso3& X_VB, const path::Trajectory& trajectory,
                        const IkOptions& options = {});

}  // namespace aimpath::arm
