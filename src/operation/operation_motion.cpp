// Operation's smoothing, timing, reach and joint motion: smooth, load_timed, set_arm,
// reach, place, solve, smooth_and_solve and the steps they share.
#include "aimpath/operation/operation.hpp"

#include <functional>
#include <iomanip>
#include <sstream>
#include <string>
#include <utility>

#include "collision_step.hpp"
#include "state.hpp"

#include "aimpath/arm/approach.hpp"
#include "aimpath/arm/joints_io.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "aimpath/operation/documents.hpp"

namespace aimpath::operation {

using detail::Cancelled;
using detail::guarded;
using detail::status_result;

namespace {

// A TIMED.json file's path rebuilt for the time-optimal timing: its samples (position,
// approach, travel direction, at least kRebuildSpacing apart along the arc length, and the
// last) fitted by a spline within kRebuildTolerance, far inside the smoothing tolerance
// the file was made with. The samples lie on a smooth spline already, so this stays on it.
constexpr double kRebuildSpacing = 1e-3;    // m
constexpr double kRebuildTolerance = 1e-4;  // m
// Rounds of the time-optimal timing, each with the joint limits lowered by what the last
// one's samples exceeded them by.
constexpr int kTimingRounds = 4;
// The largest limit_ratio taken for sampling between stations (a few percent over the
// limits, as arm::TimeOptimalOptions::joint_margin says); more is a path the arm cannot
// follow there, which validation reports.
constexpr double kSamplingExcess = 1.05;

// The path's own samples of a timed motion (a TIMED.json file may hold the approach and
// retreat too), from t = 0 and s = 0; the motion itself when it is all path.
motion::TimedTrajectory path_phase(const motion::TimedTrajectory& timed) {
  bool all_path = true;
  for (const auto& s : timed.samples) all_path = all_path && s.phase == motion::Phase::kPath;
  if (all_path) return timed;
  motion::TimedTrajectory out = timed;
  out.samples.clear();
  for (const auto& s : timed.samples)
    if (s.phase == motion::Phase::kPath) out.samples.push_back(s);
  if (out.samples.empty()) throw InputError("the timed motion has no samples of its path");
  const double t0 = out.samples.front().t, s0 = out.samples.front().s;
  for (auto& s : out.samples) {
    s.t -= t0;
    s.s -= s0;
  }
  return out;
}

motion::SmoothPath rebuilt_path(const motion::TimedTrajectory& timed, const std::string& source) {
  path::Trajectory trajectory;
  const auto& in = timed.samples;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const bool last = i + 1 == in.size();
    if (!trajectory.points.empty() && !last && in[i].s - trajectory.points.back().s < kRebuildSpacing) continue;
    if (last && !trajectory.points.empty() && in[i].s - trajectory.points.back().s < 0.5 * kRebuildSpacing &&
        trajectory.points.size() > 1)
      trajectory.points.pop_back();
    path::TrajectoryPoint pt;
    pt.p = in[i].p;
    pt.a = in[i].a;
    pt.n = in[i].n;
    pt.o = in[i].o;
    pt.s = in[i].s;
    trajectory.points.push_back(pt);
  }
  motion::SmoothOptions options;
  options.tolerance = kRebuildTolerance;
  try {
    return motion::smooth_path(trajectory, options);
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
}

// The lines that say where the time-optimal timing slows the tool below the requested
// speed, and which limit holds it there.
std::vector<std::string> slow_down_summary(const Joints& j, double requested_duration,
                                           const std::optional<motion::SmoothPath>& rebuilt,
                                           const std::string& source, double joint_margin) {
  const arm::TimeOptimalReport& r = *j.time_optimal;
  std::ostringstream head;
  head.precision(3);
  head << std::fixed << "slow-down: time-optimal under the joint limits, " << r.duration << " s (" << requested_duration
       << " s at the requested speed: x " << j.slow_down_factor << " overall); at " << r.speed << " m/s on "
       << std::setprecision(0) << 100.0 * r.at_speed_fraction << " % of the path, slower on " << r.slow.size()
       << " stretches";
  if (joint_margin != arm::TimeOptimalOptions{}.joint_margin)
    head << std::setprecision(1) << "; joint limits used at " << 100.0 * (1.0 - joint_margin)
         << " % (their 100 Hz samples exceeded them at " << 100.0 * (1.0 - arm::TimeOptimalOptions{}.joint_margin)
         << " %)";
  if (rebuilt)
    head << std::setprecision(3) << "; the path rebuilt from " << source << "'s samples (within "
         << rebuilt->max_deviation * 1e3 << " mm)";
  std::vector<std::string> lines = {head.str()};
  std::istringstream stretches(r.summary());
  for (std::string line; std::getline(stretches, line);) lines.push_back("slow: " + line);
  return lines;
}

std::vector<std::string> ik_summary(const Joints& j) {
  double max_p = 0, max_a = 0, max_r = 0;
  for (const auto& s : j.joints.samples) {
    max_p = std::max(max_p, s.position_error);
    max_a = std::max(max_a, s.approach_error);
    max_r = std::max(max_r, s.roll_residual);
  }
  std::ostringstream out;
  out.precision(3);
  out << std::fixed << "ik: arm " << j.model->name << " (" << j.model->dof() << " joints, task "
      << (j.model->dof() >= 6 ? "full pose" : "position + approach") << "), " << j.joints.samples.size()
      << " samples, " << j.timed.duration() << " s; tool error max " << max_p * 1e3 << " mm, approach max "
      << max_a * 180 / M_PI << " deg, roll residual max " << max_r * 180 / M_PI << " deg";
  return {out.str()};
}

// "approach: 0.050 m along a in 1.23 s, retreat: 0.050 m in 1.23 s (at 0.050 m/s)".
std::string approach_summary(const Joints& j, const arm::ApproachOptions& approach) {
  double t_begin[4] = {0, 0, 0, 0}, t_end[4] = {0, 0, 0, 0};
  bool seen[4] = {false, false, false, false};
  const auto& samples = j.joints.samples;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto k = static_cast<std::size_t>(samples[i].phase);
    if (!seen[k]) t_begin[k] = samples[i].t;
    seen[k] = true;
    // A part ends where the next begins (the junction sample is the next part's).
    t_end[k] = i + 1 < samples.size() ? samples[i + 1].t : samples[i].t;
  }
  const auto a = static_cast<std::size_t>(motion::Phase::kApproach), r = static_cast<std::size_t>(motion::Phase::kRetreat);
  std::ostringstream out;
  out.precision(3);
  out << std::fixed << "approach: " << approach.standoff << " m along a in " << t_end[a] - t_begin[a]
      << " s, retreat: " << approach.standoff << " m in " << t_end[r] - t_begin[r] << " s, at up to "
      << (approach.speed > 0.0 ? approach.speed : j.timed.timing.speed) << " m/s";
  return out.str();
}

// What solve() reports besides the verdict.
struct MotionLines {
  std::vector<std::string> slow, approach, collision;
};

// The joint motion of path_timed (the path's samples of a timed motion; smoothed its spline
// when smooth() made it, else null) as solve() makes it for setup at joints.X_VB (set, with
// joints.model): timed (time-optimal with setup.slow_down), solved on the branch that fits
// the whole motion best, the approach and retreat added, transits and the collision check
// against checker (of joints.model at joints.X_VB; null exactly when setup.collision is
// unset), then validated. Fills joints' motion, timing report, collision check and issue.
MotionLines solve_motion(Joints& joints, ArmSetup setup, const motion::TimedTrajectory& path_timed,
                         const motion::SmoothPath* smoothed, const std::string& source,
                         const collision::Checker* checker,
                         const std::function<void(const char*, double)>& phase) {
  MotionLines lines;
  // The IK branch is chosen clear of what the motion is checked against (the tool may
  // touch the surface on the path), and with its approach and retreat judged too, where
  // the first sample leaves the choice free.
  if (checker && !setup.solve.collision_free) {
    if (checker->has_hull() || checker->has_surface())
      setup.solve.collision_free = [checker](const Eigen::VectorXd& q) {
        return checker->clear(Iso3::Identity(), q, collision::Phase::kPath);
      };
  }
  setup.solve.standoff = setup.approach.standoff;
  double joint_margin = arm::TimeOptimalOptions{}.joint_margin;
  if (setup.slow_down) {
    // Time-optimal along the smoothed path: at the timed path's speed, acceleration and
    // rate wherever the joints allow, slower only where they do not.
    std::optional<motion::SmoothPath> rebuilt;
    if (!smoothed) {
      phase("rebuilding the path from its samples", 0.2);
      rebuilt = rebuilt_path(path_timed, source);
    }
    phase("timing to the joint limits", 0.3);
    arm::TimeOptimalOptions options;
    options.speed = path_timed.timing.speed;
    options.accel = path_timed.timing.accel;
    options.rate = path_timed.timing.rate;
    options.jerk = path_timed.timing.jerk;  // checked on the output: refused, not dropped
    options.solve = setup.solve;
    // The joint limits hold at the stations; between them, in the 100 Hz samples, they
    // may be exceeded by a little more than the margin leaves (seen on a path rebuilt from
    // a file). Then the limits are lowered by the excess and the path timed again; a
    // larger excess, or stations IK cannot solve, are left to validation.
    arm::TimeOptimalResult optimal;
    for (int round = 1;; ++round) {
      optimal = arm::time_optimal(rebuilt ? *rebuilt : *smoothed, *joints.model, setup.X_VB, options);
      const std::optional<arm::ValidationIssue> issue =
          arm::find_violation(*joints.model, optimal.joints, setup.validation);
      const bool over = issue && (issue->kind == arm::ValidationIssue::Kind::kVelocity ||
                                  issue->kind == arm::ValidationIssue::Kind::kAcceleration);
      if (!over || round == kTimingRounds || optimal.report.unreachable_stations > 0) break;
      const double ratio = arm::limit_ratio(*joints.model, optimal.joints);
      if (ratio > kSamplingExcess) break;  // not the samples between stations: validation says what
      options.joint_margin = 1.0 - (1.0 - options.joint_margin) * 0.99 / std::max(1.0, ratio * ratio);
    }
    joint_margin = options.joint_margin;
    joints.timed = std::move(optimal.timed);
    if (rebuilt) {
      // Against the planned path: the file's smoothing plus the rebuilt spline's (bounds add).
      joints.timed.tolerance = path_timed.tolerance;
      joints.timed.max_deviation = path_timed.max_deviation + rebuilt->max_deviation;
      joints.timed.max_approach_deviation = path_timed.max_approach_deviation + rebuilt->max_approach_deviation;
    }
    joints.joints = std::move(optimal.joints);
    joints.time_optimal = std::move(optimal.report);
    const double requested = path_timed.duration();
    const double actual = joints.timed.duration();
    joints.slow_down_factor = actual > requested ? requested / actual : 1.0;
    lines.slow = slow_down_summary(joints, requested, rebuilt, source, joint_margin);
  } else {
    phase("solving the joints", 0.5);
    joints.timed = path_timed;
    joints.joints = arm::solve_joint_trajectory(*joints.model, setup.X_VB, path_timed, setup.solve);
  }
  if (setup.approach.standoff > 0.0) {
    phase("approach and retreat", 0.9);
    arm::TimeOptimalOptions timing;
    timing.joint_margin = joint_margin;
    timing.solve = setup.solve;
    arm::ToolJointMotion whole = arm::with_approach_and_retreat(
        *joints.model, setup.X_VB, arm::ToolJointMotion{std::move(joints.timed), std::move(joints.joints)},
        setup.approach, setup.slow_down, timing);
    joints.timed = std::move(whole.timed);
    joints.joints = std::move(whole.joints);
    lines.approach.push_back(approach_summary(joints, setup.approach));
  }
  std::optional<arm::ValidationIssue> collision_issue;
  if (setup.collision) {
    phase("checking collisions", 0.9);
    lines.collision = detail::add_transits_and_check(joints, setup, *checker, collision_issue);
  } else {
    lines.collision.push_back("collisions: not checked (unsafe: nothing keeps the links off the hull or the scan)");
  }
  phase("validating", 0.95);
  // A transit from the arm's joints was asked for but not added (the path itself is not
  // valid or not clear): its first sample is then of course away from them; what is said
  // is what kept the transit out, the path's own first failure.
  arm::ValidationOptions validation = setup.validation;
  if (setup.collision && setup.transit_from && !joints.transit_in) validation.q_current.reset();
  joints.issue = arm::find_violation(*joints.model, joints.joints, validation);
  if (!joints.issue) joints.issue = collision_issue;
  return lines;
}

// The obstacles as seen with the vehicle moved by X_VVm, in V: the hull (fixed to the
// vehicle) moved with it, the surface where it is.
collision::Obstacles moved_obstacles(collision::Obstacles obstacles, const Iso3& X_VVm) {
  if (obstacles.hull_box) obstacles.hull_box->X_VH = X_VVm * obstacles.hull_box->X_VH;
  if (obstacles.hull_mesh) {
    auto mesh = std::make_shared<TriangleMesh>(*obstacles.hull_mesh);
    for (Vec3& v : mesh->vertices) v = X_VVm * v;
    obstacles.hull_mesh = std::move(mesh);
  }
  return obstacles;
}

// What a motion is checked against with these obstacles: obstacles_text's words.
std::string obstacles_text_of(const collision::Obstacles& obstacles, const std::shared_ptr<const SurfaceModel>& surface) {
  const collision::Obstacles o = detail::obstacles_with_surface(obstacles, surface);
  const bool hull = o.hull_box || o.hull_mesh, scan = static_cast<bool>(o.surface);
  return hull || scan ? detail::obstacles_text(hull, scan) : "nothing (no hull, no surface)";
}

// "reach: N of M planned points reachable by ARM".
std::string reach_line(const arm::ReachReport& report, const std::string& arm_name) {
  return "reach: " + std::to_string(report.reachable) + " of " + std::to_string(report.points.size()) +
         " planned points reachable by " + arm_name;
}

}  // namespace

// ---- Smoothing and timing ----

void Operation::set_motion_options(const MotionOptions& options) {
  std::lock_guard lock(state_->mutex);
  state_->motion_options = options;
  state_->drop_timed();
}

Result Operation::smooth() {
  StepScope step(*this, "smooth");
  return guarded([&]() -> Result { return smooth_step(step); });
}

Result Operation::load_timed(const std::string& path) {
  return guarded([&]() -> Result {
    auto timed = std::make_shared<Timed>();
    timed->source = path;
    timed->timed = motion::read_timed_json(path);
    std::lock_guard lock(state_->mutex);
    state_->drop_timed();
    state_->timed = std::move(timed);
    return Result{};
  });
}

// ---- The arm ----

void Operation::set_arm(ArmSetup setup) {
  auto model = setup.model ? setup.model : std::make_shared<const arm::ArmModel>(arm::paper_arm());
  std::lock_guard lock(state_->mutex);
  state_->arm = std::move(setup);
  state_->arm_model = std::move(model);
  state_->drop_reach();
  state_->drop_joints();
}

Result Operation::reach() {
  StepScope step(*this, "reach");
  return guarded([&]() -> Result {
    State::ReachStart start = state_->reach_start();
    if (!start.plan) return status_result(Status::kNotReady, "no plan: plan a path first");
    Reach& reach = *start.reach;
    step.phase("solving every planned point", 0.0);
    reach.report = arm::check_reach(*reach.model, reach.X_VB, start.plan->document.trajectory);
    const arm::ReachReport& report = reach.report;
    std::ostringstream summary;
    summary.precision(1);
    summary << std::fixed << reach_line(report, reach.model->name);
    if (report.reachable < report.points.size()) {
      summary << "; first unreachable: point " << report.first_unreachable << ", largest miss "
              << report.max_miss * 1e3 << " mm";
    }
    Result out;
    out.details.push_back(summary.str());
    return state_->publish_reach(start, std::move(out), "checking reach");
  });
}

Result Operation::place(const arm::PlaceOptions& options) {
  StepScope step(*this, "place");
  return guarded([&]() -> Result {
    State::ReachStart start = state_->reach_start();
    if (!start.plan) return status_result(Status::kNotReady, "no plan: plan a path first");
    Reach& reach = *start.reach;
    step.phase("solving every planned point", 0.0);
    const path::Trajectory& trajectory = start.plan->document.trajectory;
    reach.report = arm::check_reach(*reach.model, reach.X_VB, trajectory);
    step.phase("searching the hover pose", 0.1);
    // The arm setup's collision check at every pose judged, unless the caller gave its own:
    // the points of the path and the standoff points in the phases the tool works the
    // surface (the tool tip may touch it), the hull moving with the vehicle.
    arm::PlaceOptions search = options;
    std::shared_ptr<const collision::Checker> checker;
    if (!search.collision_free && start.collision) {
      checker = std::make_shared<const collision::Checker>(
          *reach.model, reach.X_VB, detail::obstacles_with_surface(*start.collision, start.surface));
      if (checker->has_hull() || checker->has_surface())
        search.collision_free = [checker](const Iso3& X_VVm, const Eigen::VectorXd& q, long) {
          return checker->clear(X_VVm, q, collision::Phase::kPath);
        };
    }
    // Each pose the search picks is verified as the operation would run from there: the
    // path smoothed and timed with the motion options, solved with the arm setup (its
    // timing, the approach and retreat at the search's standoff), validated and, with the
    // arm setup's collisions, checked between the samples too; transits are not planned.
    // In V: the mount moved by X_VVm, the hull with it, the surface where it is.
    ArmSetup setup;
    MotionOptions motion_options;
    {
      std::lock_guard lock(state_->mutex);
      setup = state_->arm;
      motion_options = state_->motion_options;
    }
    setup.approach.standoff = options.standoff;
    setup.transit_from.reset();
    setup.transit_back.reset();
    std::size_t verifications = 0;
    motion::SmoothPath smoothed;
    motion::TimedTrajectory timed;
    if (!search.verify) {
      try {
        smoothed = motion::smooth_path(trajectory, motion_options.smooth);
      } catch (const InputError& e) {
        if (start.plan->source.empty()) throw;
        throw InputError(start.plan->source + ": " + e.what());
      }
      timed = motion::time_path(smoothed, motion_options.timing);
      search.verify = [&](const Iso3& X_VVm) -> std::string {
        step.phase("verifying the whole motion from the pose", std::min(0.95, 0.5 + 0.1 * double(verifications++)));
        ArmSetup moved = setup;
        moved.X_VB = X_VVm * setup.X_VB;
        std::unique_ptr<const collision::Checker> moved_checker;
        if (setup.collision)
          moved_checker = std::make_unique<const collision::Checker>(
              *reach.model, moved.X_VB,
              moved_obstacles(detail::obstacles_with_surface(*setup.collision, start.surface), X_VVm));
        Joints joints;
        joints.model = reach.model;
        joints.X_VB = moved.X_VB;
        solve_motion(joints, moved, timed, &smoothed, start.plan->source, moved_checker.get(),
                     [](const char*, double) {});
        if (!joints.issue) return std::string();
        const bool too_fast = joints.issue->kind == arm::ValidationIssue::Kind::kVelocity ||
                              joints.issue->kind == arm::ValidationIssue::Kind::kAcceleration;
        return joints.issue->message() + (too_fast && !setup.slow_down ? " (try --slow-down)" : "");
      };
    }
    reach.place = arm::find_place(*reach.model, reach.X_VB, trajectory, search);
    const arm::PlaceResult& p = *reach.place;
    std::string collisions = "; collisions not checked (unsafe)";
    if (p.collisions_checked) {
      collisions = p.found ? ", clear at every point of " : ", collisions checked against ";
      collisions += checker ? detail::obstacles_text(checker->has_hull(), checker->has_surface())
                            : "what the caller's check knows";
    }
    std::ostringstream move;
    move << std::fixed << std::showpos << std::setprecision(3) << "x " << p.move_xyz.x() << " m, y " << p.move_xyz.y()
         << " m, z " << p.move_xyz.z() << " m, yaw " << std::setprecision(1) << p.move_yaw * 180.0 / M_PI << " deg";
    std::ostringstream there;
    there << std::fixed << std::setprecision(3) << p.reach.reachable << " of " << p.reach.points.size()
          << " planned points" << (options.standoff > 0.0 ? (p.standoff_reached ? " and both standoff points" : ", not both standoff points") : "")
          << " reachable on one branch, manipulability at least " << p.min_manipulability << " (margin "
          << options.min_manipulability << "), joint limits at least " << std::setprecision(1)
          << p.min_limit_margin * 180.0 / M_PI << " deg away (margin " << options.limit_margin * 180.0 / M_PI
          << " deg)" << collisions << "; "
          << p.evaluations << " poses tried";
    std::ostringstream whole;
    whole << std::fixed << std::setprecision(3)
          << "the whole motion from the moved vehicle is valid: approach, path and retreat (" << options.standoff
          << " m along a), smoothed and timed at " << motion_options.timing.speed << " m/s"
          << (setup.slow_down ? " (time-optimal under the joint limits)" : "")
          << ", solved sample by sample on one IK branch, within the joint limits";
    if (setup.collision)
      whole << " and clear of " << obstacles_text_of(*setup.collision, start.surface) << " between the samples too";
    else
      whole << "; collisions not checked (unsafe)";
    const std::string verified_count = std::to_string(p.verified_candidates) +
                                       (p.verified_candidates == 1 ? " pose" : " poses") + " verified";
    if (!p.found && !p.verification.empty())
      return status_result(Status::kFailed, "place: no hover pose within the bounds gives a valid whole motion (" +
                                                verified_count + "); the best, " + move.str() + ": " + there.str() +
                                                "; from there: " + p.verification);
    if (!p.found)
      return status_result(Status::kFailed, "place: no hover pose within the bounds meets every margin; the best, " +
                                                move.str() + ": " + there.str());
    Result out;
    out.details.push_back(reach_line(reach.report, reach.model->name) + " from here");
    out.details.push_back("place: move the vehicle by " + move.str() + " (in the vehicle frame now): from there " +
                          there.str());
    if (p.verified)
      out.details.push_back("verified: " + whole.str() + "; " + verified_count);
    return state_->publish_reach(start, std::move(out), "placing");
  });
}

Result Operation::solve() {
  StepScope step(*this, "solve");
  return guarded([&]() -> Result { return solve_step(step); });
}

Result Operation::smooth_and_solve() {
  StepScope step(*this, "smooth and solve");
  return guarded([&]() -> Result {
    Result smoothed = smooth_step(step);
    if (!smoothed.ok()) return smoothed;
    Result solved = solve_step(step);
    solved.details.insert(solved.details.begin(), smoothed.details.begin(), smoothed.details.end());
    return solved;
  });
}

// ---- Steps shared by the public ones ----

Result Operation::smooth_step(StepScope& step) {
  std::shared_ptr<const Plan> plan;
  MotionOptions options;
  std::uint64_t epoch = 0;
  {
    std::lock_guard lock(state_->mutex);
    plan = state_->plan;
    options = state_->motion_options;
    epoch = state_->timed_epoch;
  }
  if (!plan) return status_result(Status::kNotReady, "no plan: plan a path first");
  step.phase("smoothing the path", 0.0);
  auto timed = std::make_shared<Timed>();
  try {
    timed->smoothed = motion::smooth_path(plan->document.trajectory, options.smooth);
  } catch (const InputError& e) {
    if (plan->source.empty()) throw;
    throw InputError(plan->source + ": " + e.what());
  }
  step.phase("timing the path", 0.3);
  timed->timed = motion::time_path(*timed->smoothed, options.timing);
  const motion::TimedTrajectory& t = timed->timed;
  std::ostringstream summary;
  summary.precision(3);
  summary << std::fixed << "smooth: " << plan->document.trajectory.points.size() << " points ("
          << timed->smoothed->duplicates_removed << " duplicates merged), length " << t.length
          << " m, deviation max " << t.max_deviation * 1e3 << " mm (tolerance " << options.smooth.tolerance * 1e3
          << " mm), approach smoothed by max " << t.max_approach_deviation * 180.0 / M_PI << " deg";
  std::ostringstream timing;
  timing.precision(3);
  timing << std::fixed << "timing: " << t.samples.size() << " samples at " << options.timing.rate
         << " Hz, duration " << t.duration() << " s, speed " << options.timing.speed << " m/s, accel "
         << options.timing.accel << " m/s^2";
  if (options.timing.jerk > 0.0) timing << ", jerk " << options.timing.jerk << " m/s^3";
  Result out;
  out.details = {summary.str(), timing.str()};
  std::lock_guard lock(state_->mutex);
  if (state_->timed_epoch != epoch) return status_result(Status::kStale, "an input changed while smoothing");
  state_->drop_timed();
  state_->timed = std::move(timed);
  return out;
}

Result Operation::solve_step(StepScope& step) {
  std::shared_ptr<const Timed> timed;
  std::shared_ptr<const SurfaceModel> surface;
  ArmSetup setup;
  auto joints = std::make_shared<Joints>();
  std::uint64_t epoch = 0;
  {
    std::lock_guard lock(state_->mutex);
    timed = state_->timed;
    surface = state_->surface;
    setup = state_->arm;
    joints->model = state_->arm_model;
    epoch = state_->joints_epoch;
  }
  if (!timed) return status_result(Status::kNotReady, "no timed path: smooth the plan first");
  joints->X_VB = setup.X_VB;
  // One checker (the scan's box tree built once) for the branch and the motion's check.
  std::shared_ptr<const collision::Checker> motion_checker;
  if (setup.collision)
    motion_checker = std::make_shared<const collision::Checker>(
        *joints->model, setup.X_VB, detail::obstacles_with_surface(*setup.collision, surface));
  motion::TimedTrajectory path_timed;
  try {
    path_timed = path_phase(timed->timed);
  } catch (const InputError& e) {
    throw InputError(timed->source + ": " + e.what());
  }
  const MotionLines lines =
      solve_motion(*joints, setup, path_timed, timed->smoothed ? &*timed->smoothed : nullptr, timed->source,
                   motion_checker.get(), [&](const char* name, double fraction) { step.phase(name, fraction); });
  const std::vector<std::string>& slow_lines = lines.slow;
  const std::vector<std::string>& approach_lines = lines.approach;
  const std::vector<std::string>& collision_lines = lines.collision;
  Result out;
  if (joints->issue) {
    const bool too_fast = joints->issue->kind == arm::ValidationIssue::Kind::kVelocity ||
                          joints->issue->kind == arm::ValidationIssue::Kind::kAcceleration;
    out = status_result(Status::kFailed,
                        joints->issue->message() + (too_fast && !setup.slow_down ? " (try --slow-down)" : ""));
  } else {
    out.details = ik_summary(*joints);
    out.details.insert(out.details.end(), approach_lines.begin(), approach_lines.end());
    out.details.insert(out.details.end(), slow_lines.begin(), slow_lines.end());
    out.details.insert(out.details.end(), collision_lines.begin(), collision_lines.end());
    std::string valid = "valid: every sample reachable, joints within position, velocity and acceleration limits";
    if (joints->collision && joints->collision->closest)
      valid += ", clear of " + detail::obstacles_text(joints->collision_hull, joints->collision_surface);
    out.details.push_back(valid);
  }
  std::lock_guard lock(state_->mutex);
  if (state_->joints_epoch != epoch) return status_result(Status::kStale, "an input changed while solving");
  state_->drop_joints();
  state_->joints = std::move(joints);
  return out;
}

}  // namespace aimpath::operation
