// A whole rehearsal's speed: `aimpath sim` on each built-in scenario without writing files
// (hover, the sonar's sweeps at 10 Hz, meshing and planning, the upload over loopback UDP,
// execution with the 100 Hz compensation's IK, physics at 500 Hz with the arm and the
// vehicle), one thread. realtime_factor: simulated seconds per second, per CPU second
// and (/real_time) per wall second; the goal is >= 10x.
//   bench_rehearsal [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include "aimpath/rehearsal/rehearsal.hpp"

namespace {

using namespace aimpath::rehearsal;

void BM_Rehearsal(benchmark::State& state, const char* scenario) {
  RehearsalOptions options;
  options.scenario = load_scenario(scenario);
  double simulated = 0.0, physics_wall = 0.0;
  for (auto _ : state) {
    const RehearsalResult r = run_rehearsal(options);
    if (!r.metrics.pass) state.SkipWithError(("the run did not pass: " + r.metrics.message).c_str());
    simulated += r.metrics.simulated_s;
    physics_wall += r.metrics.physics_wall_s;
  }
  state.counters["realtime_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["physics_rtf"] = physics_wall > 0 ? simulated / physics_wall : 0.0;
  state.counters["simulated_s"] = simulated / static_cast<double>(state.iterations());
}

BENCHMARK_CAPTURE(BM_Rehearsal, pipeline_cleaning, "pipeline-cleaning")->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Rehearsal, pipeline_cleaning, "pipeline-cleaning")
    ->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rehearsal, sediment_sampling, "sediment-sampling")->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Rehearsal, rough_transect, "rough-transect")->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
