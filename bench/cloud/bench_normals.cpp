// Normal estimation speed (target: 1M points <= 1 s on two cores), automatic radius on a
// good multibeam scan: 1.2 cm spacing, 5 mm noise, 12 m × 12 m seabed.
//   build/<dir>/bench/cloud/bench_normals
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "aimpath/cloud/knn.hpp"
#include "aimpath/cloud/normals.hpp"

namespace {

using aimpath::PointCloud;
using aimpath::Vec3;

PointCloud seabed(std::size_t side) {
  constexpr double kSpacing = 0.012;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> jitter(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.005);
  PointCloud c;
  c.points.reserve(side * side);
  for (std::size_t i = 0; i < side; ++i) {
    for (std::size_t j = 0; j < side; ++j) {
      const double x = (static_cast<double>(i) + jitter(rng)) * kSpacing;
      const double y = (static_cast<double>(j) + jitter(rng)) * kSpacing;
      c.points.emplace_back(x, y, -1.5 + 0.03 * std::sin(5.0 * x) + noise(rng));
    }
  }
  c.width = c.points.size();
  return c;
}

// The seabed's exact upward normal at x (z = −1.5 + 0.03 sin 5x).
Vec3 seabed_normal(double x) { return Vec3(-0.15 * std::cos(5.0 * x), 0.0, 1.0).normalized(); }

// The approach error (degrees) at the points a fit radius inside the scan, median and worst:
// the accuracy that goes with the time (the noise of this scene, not a unit test's goal).
void accuracy(benchmark::State& state, const PointCloud& c, const aimpath::cloud::PointNormals& n) {
  double lo = 1e300, hi = -1e300;
  for (const Vec3& p : c.points) {
    lo = std::min(lo, p.x());
    hi = std::max(hi, p.x());
  }
  std::vector<double> deg;
  deg.reserve(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3& p = c.points[i];
    if (p.x() < lo + n.radius || p.x() > hi - n.radius || p.y() < lo + n.radius || p.y() > hi - n.radius)
      continue;  // the square scan: x and y span the same range
    const Vec3 t = seabed_normal(p.x());
    deg.push_back(std::atan2(n.normal[i].cross(t).norm(), n.normal[i].dot(t)) * 180.0 / 3.14159265358979323846);
  }
  if (deg.empty()) return;
  auto mid = deg.begin() + static_cast<std::ptrdiff_t>(deg.size() / 2);
  std::nth_element(deg.begin(), mid, deg.end());
  state.counters["median_deg"] = *mid;
  state.counters["worst_deg"] = *std::max_element(deg.begin(), deg.end());
}

// The KD-tree is built once outside the loop (the planner has one already); range(0) = threads.
void BM_EstimateNormals1M(benchmark::State& state) {
  const PointCloud c = seabed(1000);
  const aimpath::cloud::KnnIndex index(c);
  aimpath::cloud::NormalOptions o;
  o.threads = static_cast<unsigned>(state.range(0));
  o.smooth_radius = state.range(1) != 0 ? aimpath::cloud::kSmoothAtNormalRadius : 0.0;
  for (auto _ : state) {
    const auto n = aimpath::cloud::estimate_normals(c, index, o);
    benchmark::DoNotOptimize(n.normal.data());
    state.PauseTiming();  // (the results' release stays timed, as before)
    state.counters["radius_cm"] = n.radius * 100.0;
    accuracy(state, c, n);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(c.size()));
}
BENCHMARK(BM_EstimateNormals1M)
    ->ArgsProduct({{1, 2}, {0, 1}})
    ->ArgNames({"threads", "smooth"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_KnnBuild1M(benchmark::State& state) {
  const PointCloud c = seabed(1000);
  for (auto _ : state) {
    aimpath::cloud::KnnIndex index(c);
    benchmark::DoNotOptimize(index.size());
  }
}
BENCHMARK(BM_KnnBuild1M)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
