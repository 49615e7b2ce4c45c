// Ray casting on a 1M-triangle seabed (708 × 708 heightfield over 10 m × 10 m): BVH
// build, camera rays, vertical (lawnmower) rays, the batch API on 1 and 2 threads, and
// the paper's linear scan as the baseline. Plain main: prints one line per figure.
//   bench_raycast [grid_side=708] [repeats=3]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <random>
#include <ctime>
#include <vector>

#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/vertical_grid.hpp"

namespace {

using aimpath::TriangleMesh;
using aimpath::Vec3;
using aimpath::raycast::Bvh;
using aimpath::raycast::Hit;
using aimpath::raycast::Ray;
using Clock = std::chrono::steady_clock;

constexpr double kSide = 10.0;  // m

// A seabed: long swell, ripples and seeded roughness of a few centimetres.
TriangleMesh seabed(int n) {
  std::mt19937 rng(42);
  std::normal_distribution<double> rough(0.0, 0.01);
  TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(n) * n);
  const double h = kSide / (n - 1);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = i * h, y = j * h;
      mesh.vertices.emplace_back(
          x, y, -20.0 + 0.3 * std::sin(0.6 * x) * std::cos(0.4 * y) + 0.05 * std::sin(5.0 * x + 3.0 * y) + rough(rng));
    }
  }
  mesh.faces.reserve(2 * static_cast<std::size_t>(n - 1) * (n - 1));
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * n + i); };
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      mesh.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return mesh;
}

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The machine may be shared: single-thread figures use the process CPU time (what a
// dedicated core would take); the batch speed-up needs wall time and is printed as such.
struct Timing {
  double wall = 1e300;
  double cpu = 1e300;
};

// Best of `repeats` runs of f.
Timing best_of(int repeats, const std::function<void()>& f) {
  Timing best;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    const double c0 = cpu_seconds();
    f();
    best.cpu = std::min(best.cpu, cpu_seconds() - c0);
    best.wall = std::min(best.wall, std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return best;
}

// Rays from one point 2 m above the seabed's centre, in a 60° cone (a 1000 × 1000 image,
// row by row).
std::vector<Ray> camera_rays(int side) {
  std::vector<Ray> rays;
  rays.reserve(static_cast<std::size_t>(side) * side);
  const double half = std::tan(30.0 * M_PI / 180.0);
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c) {
      Ray ray;
      ray.origin = Vec3(0.5 * kSide, 0.5 * kSide, -18.0);
      ray.direction =
          Vec3(half * (2.0 * (c + 0.5) / side - 1.0), half * (2.0 * (r + 0.5) / side - 1.0), -1.0)
              .normalized();
      rays.push_back(ray);
    }
  return rays;
}

// The same rays shuffled: no coherence between neighbours.
std::vector<Ray> shuffled(std::vector<Ray> rays) {
  std::mt19937 rng(7);
  std::shuffle(rays.begin(), rays.end(), rng);
  return rays;
}

// Straight down from 2 m above, a boustrophedon raster over the seabed.
std::vector<Ray> lawnmower_rays(int side) {
  std::vector<Ray> rays;
  rays.reserve(static_cast<std::size_t>(side) * side);
  for (int r = 0; r < side; ++r)
    for (int k = 0; k < side; ++k) {
      const int c = (r % 2 == 0) ? k : side - 1 - k;
      Ray ray;
      ray.origin = Vec3(kSide * (c + 0.5) / side, kSide * (r + 0.5) / side, -18.0);
      ray.direction = Vec3(0.0, 0.0, -1.0);
      rays.push_back(ray);
    }
  return rays;
}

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
  const int n = argc > 1 ? std::atoi(argv[1]) : 708;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  const TriangleMesh mesh = seabed(n);
  const std::size_t mesh_bytes = mesh.vertices.capacity() * sizeof(Vec3) +
                                 mesh.faces.capacity() * sizeof(aimpath::Face);
  std::printf("seabed %d x %d: %zu triangles, %zu vertices\n", n, n, mesh.faces.size(),
              mesh.vertices.size());

  std::optional<Bvh> bvh;
  const Timing build = best_of(repeats, [&] { bvh.emplace(mesh); });
  std::printf("%-44s %8.3f s CPU (%.3f s wall)\n", "BVH build (binned SAH, 1 thread)", build.cpu,
              build.wall);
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
