#include "aimpath/arm/motion_plan.hpp"

namespace aimpath::arm {

MotionPlan plan_motion(const path::Trajectory& trajectory, const ArmModel& model, const MotionRequest& request) {
  MotionPlan plan;
  plan.smoothed = motion::smooth_path(trajectory, request.smooth);
  plan.timed = motion::time_path(plan.smoothed, request.timing);
  if (request.slow_down) {
    SlowDownResult slowed = slow_down(model, request.X_VB, plan.timed, request.solve);
    plan.timed = std::move(slowed.timed);
    plan.joints = std::move(slowed.joints);
    plan.slow_down_factor = slowed.factor;
  } else {
    plan.joints = solve_joint_trajectory(model, request.X_VB, plan.timed, request.solve);
  }
  plan.issue = find_violation(model, plan.joints, request.validation);
  return plan;
}

}  // namespace aimpath::arm
