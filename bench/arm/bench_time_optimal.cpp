// Time-optimal timing (arm::time_optimal) on a demo-sized path: the demo's cleaning pattern
// along the top of the pipe (template y = 0.06 sin(45 x) over 0.7 m, on a 0.15 m pipe 1 m
// ahead), ~1.44 m, for the paper's arm at its default mount, 0.05 m/s, 0.1 m/s², 100 Hz:
// stations every 1 cm (and 5 mm); beside it the uniform slow-down it replaces
// (motion::time_path + arm::slow_down) and the near-singular pass of the tests.
//   build/release/bench/arm/bench_time_optimal --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cmath>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/time_optimal.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"
#include "aimpath/path/trajectory.hpp"

namespace {

using namespace aimpath;

path::Trajectory pipe_template() {
  const double r = 0.15, zc = -1.37;
  path::Trajectory t;
  for (int i = 0; i <= 70; ++i) {
    const double xt = 0.01 * i;
    const double dx = -0.06 * std::sin(45.0 * xt);
    path::TrajectoryPoint p;
    p.p = Vec3(1.0 + dx, -0.35 + xt, zc + std::sqrt(r * r - dx * dx));
    p.a = -Vec3(dx, 0.0, p.p.z() - zc) / r;
    t.points.push_back(p);
  }
  path::complete_frames(t);
  return t;
}

// 0.5 m on the bottom past the wrist singularity (the tests' case), the branch near it.
path::Trajectory near_singularity() {
  path::Trajectory t;
  for (int i = 0; i <= 50; ++i) {
    path::TrajectoryPoint p;
    p.p = Vec3(0.55 + 0.01 * i, 0.05, -1.45);
    p.a = Vec3(0, std::sin(0.01), -std::cos(0.01));
    t.points.push_back(p);
  }
  path::complete_frames(t);
  return t;
}

void report(benchmark::State& state, const arm::TimeOptimalResult& r) {
  state.counters["length_m"] = r.report.length;
  state.counters["duration_s"] = r.report.duration;
  state.counters["stations"] = static_cast<double>(r.report.station_s.size());
  state.counters["samples"] = static_cast<double>(r.timed.samples.size());
  state.counters["at_speed"] = r.report.at_speed_fraction;
}

void BM_TimeOptimalTemplate(benchmark::State& state) {
  const motion::SmoothPath sp = motion::smooth_path(pipe_template());
  arm::TimeOptimalOptions o;
  o.step = 1e-3 * static_cast<double>(state.range(0));
  arm::TimeOptimalResult r;
  for (auto _ : state) {
    r = arm::time_optimal(sp, arm::paper_arm(), arm::default_mount(), o);
    benchmark::DoNotOptimize(r.report.duration);
  }
  report(state, r);
}
BENCHMARK(BM_TimeOptimalTemplate)->Arg(10)->Arg(5)->ArgName("step_mm")->Unit(benchmark::kMillisecond);

void BM_UniformSlowDownTemplate(benchmark::State& state) {
  const motion::SmoothPath sp = motion::smooth_path(pipe_template());
  motion::TimingOptions to;
  to.speed = 0.05;
  to.accel = 0.1;
  double duration = 0.0, factor = 1.0;
  for (auto _ : state) {
    const arm::SlowDownResult r = arm::slow_down(arm::paper_arm(), arm::default_mount(), motion::time_path(sp, to));
    duration = r.timed.duration();
    factor = r.factor;
    benchmark::DoNotOptimize(duration);
  }
  state.counters["duration_s"] = duration;
  state.counters["factor"] = factor;
}
BENCHMARK(BM_UniformSlowDownTemplate)->Unit(benchmark::kMillisecond);

void BM_TimeOptimalNearSingularity(benchmark::State& state) {
  const motion::SmoothPath sp = motion::smooth_path(near_singularity());
  const motion::PathPose p0 = sp.evaluate(0.0);
  const auto branches = arm::solve_ik_branches(arm::paper_arm(), arm::default_mount(),
                                               arm::IkTarget{p0.p, p0.a, p0.n}, arm::home(arm::paper_arm()));
  arm::TimeOptimalOptions o;
  o.solve.q_current = branches.front().q;
  for (const arm::IkSolution& b : branches)
    if (std::abs(b.q[4]) < std::abs((*o.solve.q_current)[4])) o.solve.q_current = b.q;
  arm::TimeOptimalResult r;
  for (auto _ : state) {
    r = arm::time_optimal(sp, arm::paper_arm(), arm::default_mount(), o);
    benchmark::DoNotOptimize(r.report.duration);
  }
  report(state, r);
}
BENCHMARK(BM_TimeOptimalNearSingularity)->Unit(benchmark::kMillisecond);

}  // namespace
