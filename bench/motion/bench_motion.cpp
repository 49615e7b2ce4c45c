// Smoothing, timing and IK of a 10,000-point trajectory (the goal: ≤ 50 ms on
// one core, all three together). The path: a 2 m sinuous pass on the bottom in front of
// the paper's arm at its default mount, points 0.2 mm apart, tool pointing down and tilted
// ±10° across the pass (as on a mesh); timed at 0.1 m/s, 0.1 m/s², 100 Hz; then IK of
// every sample (first sample: every branch compared) and validation. Apart: the timing
// with a jerk limit of 0.5 m/s³ (its re-timing rounds).
// Plain main: prints one line per figure (best of the repeats).
//   bench_motion [points=10000] [repeats=5]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/joint_trajectory.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"

namespace {

using namespace aimpath;
using Clock = std::chrono::steady_clock;

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

path::Trajectory sinuous(int n) {
  path::Trajectory t;
  const double length = 2.0;
  for (int i = 0; i < n; ++i) {
    const double s = length * i / (n - 1);
    // Back and forth across x = 0.6..0.95 while moving along y: a serpentine that stays
    // in reach of the arm mounted at x = 0.3.
    path::TrajectoryPoint p;
    const double y = -0.35 + 0.7 * s / length;
    p.p = Vec3(0.78 + 0.15 * std::sin(9.0 * s), y, -1.45);
    const double tilt = 0.17 * std::sin(9.0 * s);
    p.a = Vec3(std::sin(tilt), 0, -std::cos(tilt));
    t.points.push_back(p);
  }
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    const std::size_t j = i + 1 < t.points.size() ? i + 1 : i, k = j == i ? i - 1 : i;
    Vec3 d = t.points[j].p - t.points[k].p;
    d -= d.dot(t.points[i].a) * t.points[i].a;
    t.points[i].n = d.normalized();
    t.points[i].o = t.points[i].a.cross(t.points[i].n);
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const path::Trajectory traj = sinuous(n);
  const arm::ArmModel& model = arm::paper_arm();
  const Iso3 X_VB = arm::default_mount();
  motion::TimingOptions timing;
  timing.speed = 0.1;
  timing.accel = 0.1;
  motion::TimingOptions with_jerk = timing;
  with_jerk.jerk = 0.5;
  double best_smooth = 1e9, best_time = 1e9, best_ik = 1e9, best_jerk = 1e9;
  double jerk_duration = 0.0;
  std::size_t samples = 0;
  bool valid = false;
  double deviation = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    const motion::SmoothPath smoothed = motion::smooth_path(traj);
    const auto t1 = Clock::now();
    const motion::TimedTrajectory timed = motion::time_path(smoothed, timing);
    const auto t2 = Clock::now();
    const arm::JointTrajectory joints = arm::solve_joint_trajectory(model, X_VB, timed);
    valid = !arm::find_violation(model, joints).has_value();
    const auto t3 = Clock::now();
    best_smooth = std::min(best_smooth, ms(t1 - t0));
    best_time = std::min(best_time, ms(t2 - t1));
    best_ik = std::min(best_ik, ms(t3 - t2));
    const motion::TimedTrajectory jerk_limited = motion::time_path(smoothed, with_jerk);
    best_jerk = std::min(best_jerk, ms(Clock::now() - t3));
    jerk_duration = jerk_limited.duration();
    samples = timed.samples.size();
    deviation = smoothed.max_deviation;
  }
  std::printf("motion: %d points, %.2f m, %zu samples at 100 Hz (0.1 m/s)\n", n, 2.0, samples);
  std::printf("  smooth (B-spline, 2 mm bound, max deviation %.3f mm): %8.2f ms\n", deviation * 1e3, best_smooth);
  std::printf("  time (trapezoid + curvature limit, sampling):        %8.2f ms\n", best_time);
  std::printf("  IK + validation (paper 5-DOF arm, %s):             %8.2f ms\n", valid ? "valid" : "INVALID", best_ik);
  std::printf("  total:                                               %8.2f ms (target <= 50 ms)\n",
              best_smooth + best_time + best_ik);
  std::printf("  time with |jerk| <= 0.5 m/s^3 (not in the total):    %8.2f ms (%.2f s of motion)\n", best_jerk,
              jerk_duration);
  return 0;
}
