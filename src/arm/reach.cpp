#include "aimpath/arm/reach.hpp"

namespace aimpath::arm {

ReachReport check_reach(const ArmModel& model, const Iso3& X_VB, const path::Trajectory& trajectory,
                        const IkOptions& options) {
  ReachReport report;
  report.points.reserve(trajectory.points.size());
  std::optional<Eigen::VectorXd> seed;
  for (const path::TrajectoryPoint& pt : trajectory.points) {
    const IkTarget target{pt.p, pt.a, pt.n};
    IkSolution sol;
    if (seed) sol = solve_ik(model, X_VB, target, *seed, options);
    if (!seed || sol.status != IkStatus::kSolved)
      sol = solve_ik_global(model, X_VB, target, seed ? *seed : home(model), options);
    ReachPoint rp;
    rp.status = sol.status;
    rp.reachable = sol.status == IkStatus::kSolved;
    rp.miss_distance = sol.position_error;
    rp.approach_error = sol.approach_error;
    rp.roll_residual = sol.roll_residual;
    rp.q = sol.q;
    if (rp.reachable) {
      seed = sol.q;
      ++report.reachable;
    } else {
      report.max_miss = std::max(report.max_miss, sol.position_error);
    }
    report.points.push_back(std::move(rp));
  }
  report.first_unreachable = report.points.size();
  for (std::size_t i = 0; i < report.points.size(); ++i)
    if (!report.points[i].reachable) {
      report.first_unreachable = i;
      break;
    }
  return report;
}

}  // namespace aimpath::arm
