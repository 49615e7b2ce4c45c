// Plane fit speed (target: 1M points <= 50 ms on one thread) and DVL plane.
//   build/<dir>/bench/cloud/bench_plane --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "aimpath/surface/dvl_plane.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace {

using aimpath::PointCloud;
using aimpath::Vec3;

// A 20°-tilted bottom 2 m below, 10 m × 10 m, sigma 5 mm, 20 % outliers in a 2 m slab;
// optionally translated 500 km (georeferenced).
PointCloud bottom(std::size_t n, bool georeferenced) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-5.0, 5.0), slab(-1.0, 1.0), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.005);
  const Vec3 m = Vec3(std::sin(0.35), 0.0, -std::cos(0.35));
  const Vec3 e1 = m.unitOrthogonal(), e2 = m.cross(e1);
  const Vec3 offset = georeferenced ? Vec3(500000.0, 4000000.0, 0.0) : Vec3::Zero();
  PointCloud c;
  c.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double along = unit(rng) < 0.2 ? slab(rng) : noise(rng);
    c.points.push_back(offset + 2.0 * m + u(rng) * e1 + u(rng) * e2 + along * m);
  }
  c.width = n;
  return c;
}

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
