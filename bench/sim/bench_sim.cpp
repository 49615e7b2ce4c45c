// The simulator's speed: simulated seconds per second ("realtime_factor") at 500 Hz, one
// thread, headless; each benchmark twice: per second of CPU time (what one free core
// gives) and, /real_time, per wall second (what this host gave, shared or not). BM_ClosedLoop is the goal figure (>= 10x): vehicle + arm
// + hydrodynamics on every body + station keeping (allocation) + the arm's computed torque
// (a second mj_inverse per step), the arm swinging, a current with gusts. The others take
// parts away to show where the time goes.
//   bench_sim [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>

#include "aimpath/sim/closed_loop.hpp"

namespace {

using namespace aimpath;
using namespace aimpath::sim;

constexpr int kStepsPerIteration = 500;  // one simulated second at 500 Hz

Eigen::VectorXd work_pose() {
  Eigen::VectorXd q(5);
  q << 0.0, -0.9, 1.5, 0.0, 0.9;
  return q;
}

ClosedLoopOptions options() {
  ClosedLoopOptions o;
  o.world.q_trim = work_pose();
  o.world.current.speed = 0.2;
  o.world.current.direction_deg = 30.0;
  o.world.current.gust_rms = 0.02;
  return o;
}

void report(benchmark::State& state) {
  state.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kStepsPerIteration * 0.002,
                         benchmark::Counter::kIsRate);
}

void BM_ClosedLoop(benchmark::State& state) {
  ClosedLoop loop(options());
  Eigen::VectorXd A(5);
  A << 0.6, 0.5, -0.6, 0.8, -0.5;
  const double w = 2.0 * M_PI / 4.0;
  ArmReference r;
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) {
      const double t = loop.world().time();
      r.q = work_pose() + A * (1.0 - std::cos(w * t)) / 2.0;
      r.qd = A * (w * std::sin(w * t) / 2.0);
      r.qdd = A * (w * w * std::cos(w * t) / 2.0);
      loop.set_arm_reference(r);
      loop.step();
    }
  }
  report(state);
}
BENCHMARK(BM_ClosedLoop)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoop)->Unit(benchmark::kMillisecond)->UseRealTime();

// Physics and hydrodynamics only: constant controls, no controllers.
void BM_WorldStep(benchmark::State& state) {
  WorldOptions o = options().world;
  World world(o);
  Controls c;
  c.arm_torque = Eigen::VectorXd::Zero(5);
  c.thrust_command = Eigen::VectorXd::Constant(8, 10.0);
  for (auto _ : state)
    for (int i = 0; i < kStepsPerIteration; ++i) world.step(c);
  report(state);
}
BENCHMARK(BM_WorldStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WorldStep)->Unit(benchmark::kMillisecond)->UseRealTime();

// The vehicle alone with its station keeping.
void BM_VehicleStationKeeping(benchmark::State& state) {
  ClosedLoopOptions o = options();
  o.world.with_arm = false;
  ClosedLoop loop(o);
  for (auto _ : state)
    for (int i = 0; i < kStepsPerIteration; ++i) loop.step();
  report(state);
}
BENCHMARK(BM_VehicleStationKeeping)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VehicleStationKeeping)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
