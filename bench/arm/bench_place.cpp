// Where the vehicle should hover (arm::find_place) for a demo-sized transect out of reach:
// 101 points over a 0.15 m pipe lying across the bottom 1.3 m ahead (beyond the paper's
// arm from its default mount, ≈ 1.1 m), default bounds (±1, ±0.5, ±0.3 m, ±30°) and
// margins; and the reach check it repeats, from the current pose.
//   build/release/bench/arm/bench_place --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cmath>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/arm/place.hpp"
#include "aimpath/arm/reach.hpp"
#include "aimpath/path/trajectory.hpp"

namespace {

using namespace aimpath;

path::Trajectory transect_over_pipe() {
  const double r = 0.15, xc = 1.3, zc = -1.35;
  path::Trajectory t;
  for (int i = 0; i <= 100; ++i) {
    const double x = xc - 0.3 + 0.006 * i;
    path::TrajectoryPoint p;
    const double dx = x - xc;
    if (std::abs(dx) < r) {
      const double z = zc + std::sqrt(r * r - dx * dx);
      p.p = Vec3(x, 0.0, z);
      p.a = -Vec3(dx, 0.0, z - zc) / r;
    } else {
      p.p = Vec3(x, 0.0, -1.5);
      p.a = Vec3(0, 0, -1);
    }
    t.points.push_back(p);
  }
  path::complete_frames(t);
  return t;
}

void BM_FindPlace(benchmark::State& state) {
  const path::Trajectory t = transect_over_pipe();
  std::size_t evaluations = 0;
  bool found = false;
  for (auto _ : state) {
    const arm::PlaceResult r = arm::find_place(arm::paper_arm(), arm::default_mount(), t);
    evaluations = r.evaluations;
    found = r.found;
    benchmark::DoNotOptimize(r.move_xyz);
  }
  state.counters["evaluations"] = double(evaluations);
  state.counters["found"] = found ? 1.0 : 0.0;
}
BENCHMARK(BM_FindPlace)->Unit(benchmark::kMillisecond);

void BM_ReachFromHere(benchmark::State& state) {
  const path::Trajectory t = transect_over_pipe();
  for (auto _ : state) benchmark::DoNotOptimize(arm::check_reach(arm::paper_arm(), arm::default_mount(), t).reachable);
}
BENCHMARK(BM_ReachFromHere)->Unit(benchmark::kMillisecond);

}  // namespace
