// Meshing speed, one thread. Targets (docs/performance.md): a 256×512 organized range
// image in ≤ 5 ms (a ping of a stream); 1M unorganized points in ≤ 1.3 s including our pre/post-processing,
// against CGAL's Delaunay alone on the same points (BM_CgalDelaunayOnly); and the mesher's
// own triangulator alone (BM_Delaunay2dOnly); uniformly random points
// (BM_DelaunayMeshRandom) and the local edge rule's spacing grid alone (BM_GridSpacing).
#include <benchmark/benchmark.h>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "../../src/surface/delaunay2d.hpp"      // private: the mesher's triangulator
#include "../../src/surface/hilbert_order.hpp"   // private: its insertion order
#include "../../src/surface/local_spacing.hpp"   // private: the local edge rule's spacing
#include "../common/inputs.hpp"
#include "aimpath/surface/delaunay_mesher.hpp"
#include "aimpath/surface/organized_mesher.hpp"
#include "aimpath/surface/topology.hpp"

namespace {

using aimpath::PointCloud;
using aimpath::Vec3;

using aimpath::bench::unorganized;  // bench/common/inputs.hpp (shared with bench/peers)
double seabed_z(double x, double y) { return aimpath::bench::mesh_seabed_z(x, y); }

// A multibeam-like range image: 256 pings × 512 beams over ±60° across, ±10° along, of the
// seabed (ranges solved along each ray by fixed-point iteration), 1% of returns missing.
PointCloud range_image(std::size_t rows, std::size_t cols) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud cloud;
  cloud.width = cols;
  cloud.height = rows;
  cloud.points.reserve(rows * cols);
  for (std::size_t r = 0; r < rows; ++r) {
    const double along = (-10.0 + 20.0 * r / (rows - 1)) * M_PI / 180.0;
    for (std::size_t c = 0; c < cols; ++c) {
      const double across = (-60.0 + 120.0 * c / (cols - 1)) * M_PI / 180.0;
      const Vec3 d = Vec3(std::tan(along), std::tan(across), -1.0).normalized();
      double t = 2.0 / -d.z();
      for (int k = 0; k < 4; ++k) t = seabed_z(t * d.x(), t * d.y()) / d.z();
      cloud.points.push_back(u(rng) < 0.01 ? Vec3::Constant(std::nan("")) : Vec3(t * d));
    }
  }
  return cloud;
}

// A sonar stream: every ping meshed into the one MeshResult, as a vehicle's meshing loop
// would do (no allocation once warm).
void BM_OrganizedMesh(benchmark::State& state) {
  const PointCloud cloud = range_image(256, 512);
  aimpath::surface::OrganizedMeshOptions options;
  options.compute_boundary_loops = state.range(0) != 0;
  aimpath::surface::MeshResult result;
  for (auto _ : state) {
    aimpath::surface::mesh_organized(cloud, options, result);
    benchmark::DoNotOptimize(result.mesh.faces.data());
  }
  state.counters["triangles"] = static_cast<double>(result.stats.triangles);
}
BENCHMARK(BM_OrganizedMesh)->ArgName("loops")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One ping, a fresh result each time: its output memory is new to the process each time
// malloc has given it back to the OS (page faults, see docs/performance.md).
// A fresh mesher call per iteration (its result's arrays allocated anew), reporting the
// triangles made and the points given.
template <class Mesher>
void time_fresh(benchmark::State& state, const PointCloud& cloud, Mesher mesher) {
  std::size_t triangles = 0;
  for (auto _ : state) {
    const auto result = mesher(cloud);
    triangles = result.stats.triangles;
    benchmark::DoNotOptimize(result.mesh.faces.data());
  }
  state.counters["points"] = static_cast<double>(cloud.size());
  state.counters["triangles"] = static_cast<double>(triangles);
}

void BM_OrganizedMeshFresh(benchmark::State& state) {
  time_fresh(state, range_image(256, 512), [](const PointCloud& c) { return aimpath::surface::mesh_organized(c); });
}
BENCHMARK(BM_OrganizedMeshFresh)->Unit(benchmark::kMillisecond);

const auto delaunay = [](const PointCloud& c) { return aimpath::surface::mesh_delaunay(c); };

void BM_DelaunayMesh(benchmark::State& state) {
  time_fresh(state, unorganized(static_cast<std::size_t>(state.range(0))), delaunay);
}
BENCHMARK(BM_DelaunayMesh)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(3);

// Uniformly random points (no grid behind them) over the same 10 m square: the local edge
// rule's case (local_spacing.hpp), one boundary loop; and the rule's spacing grid alone.
PointCloud uniform_random(std::size_t n) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  PointCloud cloud;
  cloud.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    cloud.points.emplace_back(x, y, seabed_z(x, y));
  }
  cloud.width = n;
  return cloud;
}

void BM_DelaunayMeshRandom(benchmark::State& state) {
  const PointCloud cloud = uniform_random(static_cast<std::size_t>(state.range(0)));
  std::size_t loops = 0;
  for (auto _ : state) {
    const auto result = aimpath::surface::mesh_delaunay(cloud);
    loops = result.stats.boundary_loops;
    benchmark::DoNotOptimize(result.mesh.faces.data());
  }
  state.counters["boundary_loops"] = static_cast<double>(loops);
}
BENCHMARK(BM_DelaunayMeshRandom)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_GridSpacing(benchmark::State& state) {
  std::vector<aimpath::surface::detail::Point2> xy;
  for (const Vec3& p : uniform_random(static_cast<std::size_t>(state.range(0))).points) xy.push_back({p.x(), p.y()});
  for (auto _ : state) {
    const auto spacing = aimpath::surface::detail::grid_spacing(xy.data(), xy.size());
    benchmark::DoNotOptimize(spacing.data());
  }
}
BENCHMARK(BM_GridSpacing)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(5);

// CGAL alone: the same (Point_2, index) range insertion, no conversion back.
void BM_CgalDelaunayOnly(benchmark::State& state) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
  using Tds = CGAL::Triangulation_data_structure_2<Vb>;
  using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
  const PointCloud cloud = unorganized(static_cast<std::size_t>(state.range(0)));
  std::vector<std::pair<Kernel::Point_2, std::uint32_t>> points;
  for (std::uint32_t i = 0; i < cloud.size(); ++i) points.emplace_back(Kernel::Point_2(cloud.points[i].x(), cloud.points[i].y()), i);
  for (auto _ : state) {
    Delaunay dt(points.begin(), points.end());
    benchmark::DoNotOptimize(dt.number_of_faces());
  }
}
BENCHMARK(BM_CgalDelaunayOnly)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(3);

// The mesher's phases alone, on the same points: the Hilbert sort of the plane
// coordinates, and the triangulation of the sorted points (detail::triangulate, flat
// arrays) — against BM_CgalDelaunayOnly.
std::vector<aimpath::surface::detail::Point2> plane_points(const PointCloud& cloud) {
  std::vector<aimpath::surface::detail::Point2> xy;
  for (const Vec3& p : cloud.points) xy.push_back({p.x(), p.y()});
  return xy;
}

void BM_HilbertOrder(benchmark::State& state) {
  const auto xy = plane_points(unorganized(static_cast<std::size_t>(state.range(0))));
  for (auto _ : state) {
    const auto order = aimpath::surface::detail::hilbert_order(xy.size(), [&](std::size_t i) { return std::pair(xy[i].x, xy[i].y); });
    benchmark::DoNotOptimize(order.data());
  }
}
BENCHMARK(BM_HilbertOrder)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_BrioOrder(benchmark::State& state) {
  const auto xy = plane_points(unorganized(static_cast<std::size_t>(state.range(0))));
  for (auto _ : state) {
    const auto order = aimpath::surface::detail::brio_order(xy.size(), [&](std::size_t i) { return std::pair(xy[i].x, xy[i].y); });
    benchmark::DoNotOptimize(order.data());
  }
}
BENCHMARK(BM_BrioOrder)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(3);

// Arg brio: 1 the mesher's insertion order (brio_order: rounds, each in Hilbert order),
// 0 plain Hilbert order (for comparison: what BRIO's rounds save).
void BM_Delaunay2dOnly(benchmark::State& state) {
  const auto xy = plane_points(unorganized(static_cast<std::size_t>(state.range(0))));
  auto by_index = [&](std::size_t i) { return std::pair(xy[i].x, xy[i].y); };
  const auto order = state.range(1) != 0 ? aimpath::surface::detail::brio_order(xy.size(), by_index)
                                         : aimpath::surface::detail::hilbert_order(xy.size(), by_index);
  std::vector<aimpath::surface::detail::Point2> sorted;
  for (std::uint32_t i : order) sorted.push_back(xy[i]);
  std::size_t fallbacks = 0;
  for (auto _ : state) {
    const auto t = aimpath::surface::detail::triangulate(sorted.data(), sorted.size());
    fallbacks = t.counts.undecided_by_filter;
    benchmark::DoNotOptimize(t.triangles.data());
  }
  state.counters["exact_fallbacks"] = static_cast<double>(fallbacks);
}
BENCHMARK(BM_Delaunay2dOnly)->ArgNames({"n", "brio"})->Args({1000000, 1})->Args({1000000, 0})->Unit(benchmark::kMillisecond)->Iterations(3);

// An exact grid (gridded bathymetry, DEM exports, quantized sensors): side × side points
// x = i·h, y = j·h over the same 10 m square as unorganized(), no jitter, shuffled. With
// h = 10/side (Arg 0: 0.01, rounded) each cell's corners are cocircular up to rounding;
// with h = 2^-7 (Arg 1: exact binary) exactly. Either way the float filter cannot decide
// most in-circle tests of the cells' diagonals (the exact stages' worst case).
PointCloud grid(std::size_t side, bool binary_spacing) {
  const double h = binary_spacing ? 0x1p-7 : 10.0 / static_cast<double>(side);
  PointCloud cloud;
  cloud.points.reserve(side * side);
  for (std::size_t j = 0; j < side; ++j) {
    for (std::size_t i = 0; i < side; ++i) {
      const double x = static_cast<double>(i) * h, y = static_cast<double>(j) * h;
      cloud.points.emplace_back(x, y, seabed_z(x, y));
    }
  }
  std::mt19937 rng(3);
  std::shuffle(cloud.points.begin(), cloud.points.end(), rng);
  cloud.width = cloud.points.size();
  return cloud;
}

void BM_Delaunay2dGrid(benchmark::State& state) {
  const auto xy = plane_points(grid(1000, state.range(0) != 0));
  const auto order = aimpath::surface::detail::brio_order(xy.size(), [&](std::size_t i) { return std::pair(xy[i].x, xy[i].y); });
  std::vector<aimpath::surface::detail::Point2> sorted;
  for (std::uint32_t i : order) sorted.push_back(xy[i]);
  aimpath::surface::detail::PredicateCounts counts;
  for (auto _ : state) {
    const auto t = aimpath::surface::detail::triangulate(sorted.data(), sorted.size());
    counts = t.counts;
    benchmark::DoNotOptimize(t.triangles.data());
  }
  // The calls the float filter left, and which exact stage decided them.
  state.counters["exact_fallbacks"] = static_cast<double>(counts.undecided_by_filter);
  state.counters["integer"] = static_cast<double>(counts.stage_integer);
  state.counters["stage_b"] = static_cast<double>(counts.stage_b);
  state.counters["stage_exact"] = static_cast<double>(counts.stage_exact);
  state.counters["cgal"] = static_cast<double>(counts.cgal);
}
BENCHMARK(BM_Delaunay2dGrid)->ArgName("binary_h")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_DelaunayMeshGrid(benchmark::State& state) {
  time_fresh(state, grid(1000, state.range(0) != 0), delaunay);
}
BENCHMARK(BM_DelaunayMeshGrid)->ArgName("binary_h")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_BuildTopology(benchmark::State& state) {
  const auto result = aimpath::surface::mesh_organized(range_image(256, 512));
  for (auto _ : state) {
    const auto topology = aimpath::surface::build_topology(result.mesh);
    benchmark::DoNotOptimize(topology.neighbour.data());
  }
  state.counters["faces"] = static_cast<double>(result.mesh.faces.size());
}
BENCHMARK(BM_BuildTopology)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
