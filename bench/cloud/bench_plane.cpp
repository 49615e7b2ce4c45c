// Plane fit speed (target: 1M points <= 50 ms on one thread) and DVL plane.
//   build/<dir>/bench/cloud/bench_plane --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "../common/inputs.hpp"
#include "aimpath/surface/dvl_plane.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace {

using aimpath::PointCloud;
using aimpath::Vec3;

// The tilted bottom with outliers: bench/common/inputs.hpp (shared with bench/peers).
using aimpath::bench::bottom;

void BM_FitPlane(benchmark::State& state) {
  const PointCloud c = bottom(static_cast<std::size_t>(state.range(0)), state.range(1) != 0);
  for (auto _ : state) {
    const auto fit = aimpath::surface::fit_plane(c);
    benchmark::DoNotOptimize(fit.plane.d);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_FitPlane)
    ->ArgsProduct({{10000, 100000, 1000000}, {0, 1}})
    ->ArgNames({"points", "georef"})
    ->Unit(benchmark::kMillisecond);

void BM_FitPlaneFixedThreshold(benchmark::State& state) {
  const PointCloud c = bottom(1000000, false);
  aimpath::surface::PlaneFitOptions o;
  o.inlier_threshold = 0.015;
  for (auto _ : state) {
    const auto fit = aimpath::surface::fit_plane(c, o);
    benchmark::DoNotOptimize(fit.plane.d);
  }
}
BENCHMARK(BM_FitPlaneFixedThreshold)->Unit(benchmark::kMillisecond);

void BM_DvlPlane(benchmark::State& state) {
  std::vector<aimpath::surface::DvlBeam> beams(4);
  for (int k = 0; k < 4; ++k) {
    const double a = 0.785 + 1.571 * k;
    beams[static_cast<std::size_t>(k)].direction_V = Vec3(0.5 * std::cos(a), 0.5 * std::sin(a), -0.866);
    beams[static_cast<std::size_t>(k)].range = 3.0 + 0.1 * k;
  }
  for (auto _ : state) {
    const auto fit = aimpath::surface::dvl_plane(beams);
    benchmark::DoNotOptimize(fit.plane.d);
  }
}
BENCHMARK(BM_DvlPlane);

}  // namespace

BENCHMARK_MAIN();
