// The operator's wait, end to end: `aimpath plan` with default settings on a 1M-point
// unorganized seabed scan (the built-in scene's bottom and pipe over 10 m × 10 m, a 1 cm
// jittered sampling from above as a mosaic of pings gives, 5 mm noise: seeded), against
// `aimpath mesh` of the same file, each run as the
// command runs (a child process: reading the file, everything, writing the result).
// Alternating runs in one process, so that a loaded machine slows both alike; wall time
// and the children's CPU time (user + system) per run, medians.
//
//   bench_plan [AIMPATH_BINARY] [--points N] [--rounds R] [--keep DIR]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/scene/sampling.hpp"
#include "aimpath/scene/scene.hpp"

namespace {

struct Run {
  double wall_s = 0.0;
  double cpu_s = 0.0;
  int status = 0;
};

double cpu_of_children() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

Run run(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const double cpu0 = cpu_of_children();
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    execv(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  Run r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_s = cpu_of_children() - cpu0;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string binary = AIMPATH_BINARY;
  std::size_t points = 1000000;
  int rounds = 3;
  std::filesystem::path dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--points" && i + 1 < argc) {
      points = std::stoul(argv[++i]);
    } else if (a == "--rounds" && i + 1 < argc) {
      rounds = std::max(1, std::stoi(argv[++i]));
    } else if (a == "--keep" && i + 1 < argc) {
      dir = argv[++i];
    } else {
      binary = a;
    }
  }
  const bool keep = !dir.empty();
  if (!keep) dir = std::filesystem::temp_directory_path() / ("aimpath_bench_plan_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);

  // The scene's bottom and pipe (x from 0.2 m, the pipe across at x = 1 m), sampled at the
  // spacing that gives `points` over 10 m × 10 m.
  aimpath::scene::GridSampling sampling;
  sampling.region = {0.2, 10.2, -5.0, 5.0};
  sampling.spacing = 10.0 / std::sqrt(static_cast<double>(points));
  sampling.noise = 0.005;
  const aimpath::PointCloud cloud = aimpath::scene::sample_unorganized(aimpath::scene::default_scene(), sampling);
  const std::string scan = (dir / "scan.ply").string();
  aimpath::io::write_ply(scan, cloud);
  const std::string targets = (dir / "targets.json").string();
  std::ofstream(targets) << R"({"rays": [{"origin": [0.6, -0.4, 0], "direction": [0, 0, -1]},)"
                            R"( {"origin": [1.4, 0.4, 0], "direction": [0, 0, -1]}]})" "\n";
  std::printf("bench_plan: %zu points (spacing %.2f mm), %s, %d rounds\n", cloud.points.size(),
              10.0 / std::sqrt(static_cast<double>(points)) * 1e3, binary.c_str(), rounds);

  const std::vector<std::string> mesh = {binary, "mesh", scan, "-o", (dir / "mesh.ply").string(), "--quiet"};
  // across the pipe, whose steep flank is sampled thinly from above: --bridge-gaps (as the
  // README's transect) joins where the mesh leaves gaps there; every other setting default
  const std::vector<std::string> plan = {binary, "plan", "--surface", scan, "--targets", targets,
                                         "--bridge-gaps", "-o", (dir / "traj.json").string(), "--quiet"};
  std::vector<double> mesh_wall, mesh_cpu, plan_wall, plan_cpu;
  for (int r = 0; r < rounds; ++r) {
    const Run m = run(mesh), p = run(plan);
    if (m.status != 0 || p.status != 0) {
      std::fprintf(stderr, "bench_plan: mesh exited %d, plan exited %d (files in %s)\n", m.status, p.status,
                   dir.c_str());
      return 1;
    }
    mesh_wall.push_back(m.wall_s);
    mesh_cpu.push_back(m.cpu_s);
    plan_wall.push_back(p.wall_s);
    plan_cpu.push_back(p.cpu_s);
    std::printf("  round %d: mesh %.3f s wall %.3f s cpu, plan %.3f s wall %.3f s cpu\n", r + 1, m.wall_s,
                m.cpu_s, p.wall_s, p.cpu_s);
  }
  std::printf("median: mesh %.3f s wall %.3f s cpu; plan %.3f s wall %.3f s cpu; plan / mesh %.2f wall, %.2f cpu\n",
              median(mesh_wall), median(mesh_cpu), median(plan_wall), median(plan_cpu),
              median(plan_wall) / median(mesh_wall), median(plan_cpu) / median(mesh_cpu));
  if (!keep) std::filesystem::remove_all(dir);
  return 0;
}
