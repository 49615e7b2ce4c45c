// Ray casting on a 1M-triangle seabed (708 × 708 heightfield over 10 m × 10 m): BVH
// build, camera rays, vertical (lawnmower) rays, the batch API on 1 and 2 threads, and
// the paper's linear scan as the baseline. Plain main: prints one line per figure.
//   bench_raycast [grid_side=708] [repeats=3] [bvh]   (bvh: the BVH build, size and camera
//   and vertical rays only, for quick comparisons)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <ctime>
#include <vector>

#include "../common/inputs.hpp"
#include "../common/timing.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/vertical_grid.hpp"
#include "bvh_isa.hpp"  // src/raycast: which instruction set ran

namespace {

using aimpath::TriangleMesh;
using aimpath::Vec3;
using aimpath::raycast::Bvh;
using aimpath::raycast::Hit;
using aimpath::raycast::Ray;

// The seabed mesh and the rays: bench/common/inputs.hpp (shared with bench/peers).
using aimpath::bench::camera_rays;
using aimpath::bench::lawnmower_rays;
using aimpath::bench::seabed;
using aimpath::bench::shuffled;

using aimpath::bench::best_of;
using aimpath::bench::cpu_seconds;
using aimpath::bench::Timing;

struct RunResult {
  double seconds;
  std::size_t hits;
};

RunResult run_single(const Bvh& bvh, const std::vector<Ray>& rays, bool hint, int repeats) {
  std::size_t hits = 0;
  const double s = best_of(repeats, [&] {
                     hits = 0;
    std::uint32_t h = 0;
    for (const Ray& ray : rays) hits += bvh.first_hit(ray, hint ? &h : nullptr).has_value();
  }).cpu;
  return {s, hits};
}

double run_batch(const Bvh& bvh, const std::vector<Ray>& rays, int threads, int repeats) {
  std::vector<std::optional<Hit>> out(rays.size());
  return best_of(repeats, [&] { bvh.first_hits(rays, out, threads); }).wall;
}

void report(const char* what, std::size_t n, const RunResult& r) {
  std::printf("%-44s %8.2f M rays/s  (%zu rays, %zu hits, %.3f s CPU)\n", what,
              n / r.seconds * 1e-6, n, r.hits, r.seconds);
}

}  // namespace

int main(int argc, char** argv) {
  // bench_raycast [GRID_SIDE [REPEATS [bvh]]]: integers in range, else usage and exit 2.
  auto integer = [&](int i, int fallback, long lo) {
    if (argc <= i) return fallback;
    char* end = nullptr;
    const long value = std::strtol(argv[i], &end, 10);
    if (end == argv[i] || *end != '\0' || value < lo || value > 100000) {
      std::fprintf(stderr, "bench_raycast: argument %d '%s': expected an integer in [%ld, 100000]\n"
                           "usage: bench_raycast [GRID_SIDE (708) [REPEATS (3) [bvh]]]\n", i, argv[i], lo);
      std::exit(2);
    }
    return static_cast<int>(value);
  };
  const int n = integer(1, 708, 2);
  const int repeats = integer(2, 3, 1);
  const bool bvh_only = argc > 3 && std::string(argv[3]) == "bvh";
  const TriangleMesh mesh = seabed(n);
  const std::size_t mesh_bytes = mesh.vertices.capacity() * sizeof(Vec3) +
                                 mesh.faces.capacity() * sizeof(aimpath::Face);
  std::printf("seabed %d x %d: %zu triangles, %zu vertices\n", n, n, mesh.faces.size(),
              mesh.vertices.size());

  std::optional<Bvh> bvh;
  const Timing build = best_of(repeats, [&] { bvh.emplace(mesh); });
  std::printf("%-44s %8.3f s CPU (%.3f s wall)\n", "BVH build (binned SAH, 1 thread)", build.cpu,
              build.wall);
  const char* isa_names[] = {"plain C++", "SSE", "AVX2", "AVX-512"};
  std::printf("%-44s %s\n", "BVH box and leaf tests",
              isa_names[static_cast<int>(aimpath::raycast::detail::bvh_isa())]);
  std::printf("%-44s %8zu nodes, depth %d, %.1f MB BVH + %.1f MB mesh = %.1f MB\n",
              "BVH size", bvh->num_nodes(), bvh->depth(), bvh->memory_bytes() / 1e6,
              mesh_bytes / 1e6, (bvh->memory_bytes() + mesh_bytes) / 1e6);

  const std::vector<Ray> camera = camera_rays(1000);
  const std::vector<Ray> camera_random = shuffled(camera);
  const std::vector<Ray> vertical = lawnmower_rays(1000);
  report("camera rays, 1 thread", camera.size(), run_single(*bvh, camera, false, repeats));
  report("camera rays, 1 thread, hint", camera.size(), run_single(*bvh, camera, true, repeats));
  report("camera rays shuffled, 1 thread", camera.size(),
         run_single(*bvh, camera_random, false, repeats));
  report("vertical rays, 1 thread", vertical.size(), run_single(*bvh, vertical, false, repeats));
  report("vertical rays, 1 thread, hint", vertical.size(),
         run_single(*bvh, vertical, true, repeats));
  if (bvh_only) return 0;

  // The 2.5D structure of a seabed scan: a grid over (x, y) for vertical rays.
  std::optional<aimpath::raycast::VerticalGrid> grid;
  const Timing grid_build = best_of(repeats, [&] { grid.emplace(mesh); });
  std::printf("%-44s %8.3f s CPU, %zu cells, %.1f MB\n", "vertical grid build (1 thread)", grid_build.cpu,
              grid->num_cells(), grid->memory_bytes() / 1e6);
  {
    std::size_t hits = 0;
    const double s = best_of(repeats, [&] {
                       hits = 0;
                       for (const Ray& ray : vertical) hits += grid->first_hit(ray).has_value();
                     }).cpu;
    report("vertical rays, 1 thread, vertical grid", vertical.size(), {s, hits});
  }

  for (const auto* set : {&camera, &vertical}) {
    const char* name = set == &camera ? "camera" : "vertical";
    const double one = run_batch(*bvh, *set, 1, repeats);
    const double two = run_batch(*bvh, *set, 2, repeats);
    std::printf("batch %-8s wall: 1 thread %6.2f M rays/s, 2 threads %6.2f M rays/s: %.2fx\n", name,
                set->size() / one * 1e-6, set->size() / two * 1e-6, one / two);
  }

  // The paper's linear scan over every triangle, on a few rays of each kind (the hint
  // helps it on the raster: the previous ray's triangle is usually the nearest, but the
  // scan must still try every other triangle).
  for (const auto* set : {&camera, &vertical}) {
    std::vector<Ray> few;
    for (std::size_t i = 0; i < set->size() && few.size() < 20; i += 997) few.push_back((*set)[i]);
    std::size_t hits = 0;
    std::uint32_t hint = 0;
    const double s = best_of(1, [&] {
                       for (const Ray& ray : few)
                         hits += aimpath::raycast::first_hit_brute_force(mesh, ray, &hint).has_value();
                     }).cpu;
    std::printf("%-44s %8.1f rays/s  (%zu rays, %zu hits, %.3f s)\n",
                set == &camera ? "linear scan (paper), camera rays" : "linear scan (paper), vertical rays",
                few.size() / s, few.size(), hits, s);
  }
  return 0;
}
