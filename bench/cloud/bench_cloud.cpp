// Cloud-stage speed: KD-tree build and queries, voxel grid, outlier removal, spacing.
//   build/<dir>/bench/cloud/bench_cloud
#include <benchmark/benchmark.h>

#include <random>

#include "aimpath/cloud/knn.hpp"
#include "aimpath/cloud/outlier_removal.hpp"
#include "aimpath/cloud/spacing.hpp"
#include "aimpath/cloud/voxel_grid.hpp"

namespace {

using aimpath::PointCloud;
using aimpath::Vec3;

// A 10 m × 10 m seabed patch with 2 cm relief.
PointCloud seabed(std::size_t n) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 10.0), z(-0.01, 0.01);
  PointCloud c;
  c.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), -3.0 + z(rng));
  c.width = n;
  return c;
}

void BM_KnnBuild(benchmark::State& state) {
  const PointCloud c = seabed(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    aimpath::cloud::KnnIndex index(c);
    benchmark::DoNotOptimize(index.size());
  }
}
BENCHMARK(BM_KnnBuild)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);

void BM_Knn10(benchmark::State& state) {
  const PointCloud c = seabed(1000000);
  const aimpath::cloud::KnnIndex index(c);
  std::vector<aimpath::cloud::Neighbour> out;
  std::size_t i = 0;
  for (auto _ : state) {
    index.knn(c.points[i++ % c.size()], 10, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_Knn10);

void BM_VoxelDownsample(benchmark::State& state) {
  const PointCloud c = seabed(1000000);
  for (auto _ : state) benchmark::DoNotOptimize(aimpath::cloud::voxel_downsample(c, 0.05).size());
}
BENCHMARK(BM_VoxelDownsample)->Unit(benchmark::kMillisecond);

void BM_StatisticalOutliers(benchmark::State& state) {
  const PointCloud c = seabed(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(aimpath::cloud::remove_statistical_outliers(c, 10, 1.0).removed);
}
BENCHMARK(BM_StatisticalOutliers)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_EstimateSpacing(benchmark::State& state) {
  const PointCloud c = seabed(1000000);
  const aimpath::cloud::KnnIndex index(c);
  for (auto _ : state) benchmark::DoNotOptimize(aimpath::cloud::estimate_spacing(index));
}
BENCHMARK(BM_EstimateSpacing)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
