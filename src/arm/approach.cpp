#include "aimpath/arm/approach.hpp"

#include <cmath>
#include <string>
#include <utility>

#include "aimpath/core/error.hpp"

namespace aimpath::arm {
namespace {

// The shortest standoff taken: below it the line's two points merge (smooth_path merges
// points closer than 1 µm) and there is nothing to time.
constexpr double kMinStandoff = 1e-3;
// The line is exact: two points, fitted far inside any tolerance.
constexpr double kLineTolerance = 1e-5;

void check(double v, bool positive_only, const char* what) {
  if (!std::isfinite(v) || v < 0.0 || (positive_only && v == 0.0))
    throw InputError(std::string("approach: ") + what + " must be finite and >= 0, got " + std::to_string(v));
}

// One part of the motion, timed and solved, seeded on the path's branch at q_seed.
ToolJointMotion solve_part(const ArmModel& model, const Iso3& X_VB, const motion::SmoothPath& line,
                           const motion::TimedTrajectory& path, double speed, const Eigen::VectorXd& q_seed,
                           bool joint_limits, const TimeOptimalOptions& timing, motion::Phase phase) {
  ToolJointMotion part;
  if (joint_limits) {
    TimeOptimalOptions o = timing;
    o.speed = speed;
    o.accel = path.timing.accel;
    o.rate = path.timing.rate;
    o.solve.q_current = q_seed;
    TimeOptimalResult r = time_optimal(line, model, X_VB, o);
    part.timed = std::move(r.timed);
    part.joints = std::move(r.joints);
  } else {
    motion::TimingOptions o;
    o.speed = speed;
    o.accel = path.timing.accel;
    o.rate = path.timing.rate;
    o.jerk = path.timing.jerk;  // the path's jerk limit holds on the way to it and back
    part.timed = motion::time_path(line, o);
    SolveOptions so = timing.solve;
    so.q_current = q_seed;
    part.joints = solve_joint_trajectory(model, X_VB, part.timed, so);
  }
  for (auto& s : part.timed.samples) s.phase = phase;
  for (auto& s : part.joints.samples) s.phase = phase;
  return part;
}

// Appends part to out, its start on the controller's grid after out's end (see the header).
void append(ToolJointMotion& out, ToolJointMotion part) {
  if (out.timed.samples.empty()) {
    out = std::move(part);
    return;
  }
  const double rate = out.timed.timing.rate;
  const double end = out.timed.samples.back().t;
  const double s_end = out.timed.samples.back().s;
  const double grid = std::ceil(end * rate - 1e-9) / rate;
  if (grid - end < 0.5 / rate && out.timed.samples.size() > 1) {
    // The part's first sample (the same pose, at rest) takes the place of out's last.
    out.timed.samples.pop_back();
    out.joints.samples.pop_back();
  }
  for (std::size_t i = 0; i < part.timed.samples.size(); ++i) {
    motion::TimedSample ts = part.timed.samples[i];
    JointSample js = std::move(part.joints.samples[i]);
    ts.t += grid;
    ts.s += s_end;
    js.t = ts.t;
    out.timed.samples.push_back(std::move(ts));
    out.joints.samples.push_back(std::move(js));
  }
}

}  // namespace

motion::SmoothPath approach_line(const motion::TimedSample& pose, double standoff, bool retreat) {
  path::Trajectory line;
  path::TrajectoryPoint far, near;
  near.p = pose.p;
  far.p = pose.p - standoff * pose.a;
  for (path::TrajectoryPoint* p : {&far, &near}) {
    p->a = pose.a;
    p->n = pose.n;
    p->o = pose.a.cross(pose.n);
  }
  line.points = retreat ? std::vector<path::TrajectoryPoint>{near, far} : std::vector<path::TrajectoryPoint>{far, near};
  line.points[1].s = standoff;
  motion::SmoothOptions options;
  options.tolerance = kLineTolerance;
  return motion::smooth_path(line, options);
}

ToolJointMotion with_approach_and_retreat(const ArmModel& model, const Iso3& X_VB, const ToolJointMotion& path,
                                          const ApproachOptions& options, bool joint_limits,
                                          const TimeOptimalOptions& timing) {
  check(options.standoff, false, "standoff");
  check(options.speed, false, "speed");
  if (path.timed.samples.empty() || path.timed.samples.size() != path.joints.samples.size())
    throw InputError("approach: the path's motion is empty or its tool and joint samples differ in number");
  const double v_path = path.timed.timing.speed;
  if (options.speed > v_path * (1.0 + 1e-12))
    throw InputError("approach: speed " + std::to_string(options.speed) + " m/s exceeds the path's speed " +
                     std::to_string(v_path) + " m/s");
  if (options.standoff == 0.0) return path;
  if (options.standoff < kMinStandoff)
    throw InputError("approach: standoff must be 0 (none) or at least 0.001 m, got " + std::to_string(options.standoff));
  const double speed = options.speed > 0.0 ? options.speed : v_path;

  ToolJointMotion path_part = path;
  for (auto& s : path_part.timed.samples) s.phase = motion::Phase::kPath;
  for (auto& s : path_part.joints.samples) s.phase = motion::Phase::kPath;
  ToolJointMotion approach =
      solve_part(model, X_VB, approach_line(path.timed.samples.front(), options.standoff, false), path.timed, speed,
                 path.joints.samples.front().q, joint_limits, timing, motion::Phase::kApproach);
  ToolJointMotion retreat =
      solve_part(model, X_VB, approach_line(path.timed.samples.back(), options.standoff, true), path.timed, speed,
                 path.joints.samples.back().q, joint_limits, timing, motion::Phase::kRetreat);

  ToolJointMotion out;
  out.timed.timing = path.timed.timing;
  append(out, std::move(approach));
  out.timed.timing = path.timed.timing;
  out.timed.tolerance = path.timed.tolerance;
  out.timed.length = path.timed.length;
  out.timed.max_deviation = path.timed.max_deviation;
  out.timed.max_approach_deviation = path.timed.max_approach_deviation;
  out.joints.joint_names = path.joints.joint_names;
  append(out, std::move(path_part));
  append(out, std::move(retreat));
  differentiate(out.joints);
  return out;
}

}  // namespace aimpath::arm
