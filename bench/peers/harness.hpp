// Harness of the side-by-side runs: each measurement runs in a forked child so its
// peak memory is its own, and prints one JSON line
//   {"task":..,"impl":..,"size":..,"seconds":..,"throughput":..,"peak_mb":..,...}
// on stdout (progress goes to stderr). The parent only generates inputs (plain C++, no peer
// library, so no thread pool exists when it forks). scripts/bench-peers merges the lines.
//
// Times: "seconds" is the least process CPU time of `repeats` runs (what a dedicated
// core takes: the machine may be shared), "wall" the least wall time; multi-threaded
// rows ("threads" > 1) report wall time as "seconds". peak_mb: the child's VmHWM at the end
// minus its RSS when it starts (the inputs it inherits are not counted; see
// start_peak_measure).
#pragma once

#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "../common/timing.hpp"

namespace aimpath::bench {

/// One result line. Extra fields are kept in insertion order.
struct Record {
  Record(std::string task_, std::string impl_, double size_)
      : task(std::move(task_)), impl(std::move(impl_)), size(size_) {}
  std::string task, impl;
  double size = 0.0;
  double seconds = 0.0;
  double throughput = 0.0;  // items per second (rays, points); 0 = not meaningful
  int threads = 1;
  double peak_mb = -1.0;  // < 0: the child's peak at its end (see mark_peak)
  std::vector<std::pair<std::string, std::string>> extra;  // key -> JSON value text

  Record& num(const std::string& key, double v) {
    char buf[64];
    if (std::isfinite(v))
      std::snprintf(buf, sizeof buf, "%.9g", v);
    else
      std::snprintf(buf, sizeof buf, "null");
    extra.emplace_back(key, buf);
    return *this;
  }
  Record& str(const std::string& key, const std::string& v) {
    extra.emplace_back(key, "\"" + v + "\"");
    return *this;
  }
  /// seconds/throughput from a timing over `items` items (CPU time on one thread, wall on more).
  Record& timed(const Timing& t, double items) {
    seconds = threads > 1 ? t.wall : t.cpu;
    throughput = items > 0 && seconds > 0 ? items / seconds : 0.0;
    num("cpu_seconds", t.cpu);
    num("wall_seconds", t.wall);
    return *this;
  }
};

inline double vm_hwm_mb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return 0.0;
  char line[256];
  double kb = 0.0;
  while (std::fgets(line, sizeof line, f) != nullptr)
    if (std::strncmp(line, "VmHWM:", 6) == 0) kb = std::atof(line + 6);
  std::fclose(f);
  return kb / 1024.0;
}

/// Starts the peak-memory measure: hands freed heap memory back to the system (the forked
/// child inherits the generator's freed, still resident blocks, which would hide its own
/// allocations), resets the kernel's high-water mark to the current RSS (clear_refs "5")
/// and returns it.
inline double start_peak_measure() {
  malloc_trim(0);
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
  return vm_hwm_mb();
}

/// VmHWM of the measuring child when it started measuring (set by run_isolated).
inline double& child_hwm0_mb() {
  static double hwm0 = 0.0;
  return hwm0;
}

/// The child's peak so far, for a record measured before later work raises the peak (e.g.
/// a build followed by ray casting that allocates its outputs).
inline double peak_so_far_mb() { return std::max(0.0, vm_hwm_mb() - child_hwm0_mb()); }

inline void print_record(const Record& r, double peak_mb) {
  if (r.peak_mb >= 0.0) peak_mb = r.peak_mb;
  std::string s = "{\"task\":\"" + r.task + "\",\"impl\":\"" + r.impl + "\"";
  char buf[256];
  std::snprintf(buf, sizeof buf, ",\"size\":%.0f,\"seconds\":%.9g,\"throughput\":%.9g,\"threads\":%d,\"peak_mb\":%.1f",
                r.size, r.seconds, r.throughput, r.threads, peak_mb);
  s += buf;
  for (const auto& [k, v] : r.extra) s += ",\"" + k + "\":" + v;
  s += "}\n";
  std::fputs(s.c_str(), stdout);
  std::fflush(stdout);
}

/// Runs each of f's records-producing body in a forked child; f returns one or more records
/// (all share the child's peak memory). A child that fails is reported on stderr and skipped.
inline void run_isolated(const std::string& label, const std::function<std::vector<Record>()>& f) {
  std::fflush(stdout);
  std::fflush(stderr);
  if (std::getenv("PEERS_NO_FORK") != nullptr) {  // in-process (peak_mb then only rises)
    child_hwm0_mb() = start_peak_measure();
    const std::vector<Record> records = f();
    for (const Record& r : records) print_record(r, peak_so_far_mb());
    return;
  }
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    return;
  }
  if (pid == 0) {
    int rc = 0;
    try {
      child_hwm0_mb() = start_peak_measure();
      const std::vector<Record> records = f();
      const double peak = peak_so_far_mb();
      for (const Record& r : records) print_record(r, peak);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: failed: %s\n", label.c_str(), e.what());
      rc = 1;
    } catch (...) {
      std::fprintf(stderr, "%s: failed\n", label.c_str());
      rc = 1;
    }
    std::fflush(stdout);
    std::fflush(stderr);
    _exit(rc);
  }
  int status = 0;
  const auto t0 = std::chrono::steady_clock::now();
  waitpid(pid, &status, 0);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (WIFSIGNALED(status))
    std::fprintf(stderr, "%s: killed by signal %d\n", label.c_str(), WTERMSIG(status));
  else
    std::fprintf(stderr, "  %-48s %7.2f s\n", label.c_str(), s);
}

/// Command line shared by the peer programs:  [--min-exp 3] [--max-exp E] [--tasks raycast,mesh,plane]
/// [--repeats R] [--rays-side S]. Sizes 10^3 .. 10^E.
struct Options {
  int min_exp = 3;
  int max_exp = 6;
  int repeats = 2;
  int rays_side = 1000;  // camera and raster images of rays_side², the same count of random rays
  int gp3_max_exp = 5;   // PCL greedy projection: 10^3 .. 10^gp3_max_exp (10^6 takes ~35 s)
  int bpa_max_exp = 5;   // Open3D ball pivoting
  std::string tasks = "raycast,mesh,plane";
  bool has(const char* task) const { return tasks.find(task) != std::string::npos; }
  std::vector<double> sizes() const {
    std::vector<double> s;
    for (int e = min_exp; e <= max_exp; ++e) s.push_back(std::pow(10.0, e));
    return s;
  }
};

/// Parses the command line, and makes malloc keep what is freed (no trimming, no mmap per
/// large block) so the best of the repeats runs warm: first-touch page faults (expensive
/// on a VM; docs/performance.md) are then out of every implementation's figures alike.
/// Call first in main.
inline Options parse_options(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, -1);
  Options o;
  const char* kUsage =
      "usage: %s [--tasks raycast,mesh,plane] [--min-exp N] [--max-exp N] [--repeats N] "
      "[--rays-side N] [--gp3-max-exp N] [--bpa-max-exp N]\n";
  auto usage = [&](const std::string& why) {
    std::fprintf(stderr, "%s: %s\n", argv[0], why.c_str());
    std::fprintf(stderr, kUsage, argv[0]);
    std::exit(2);
  };
  // A whole number in [lo, hi], else a usage error naming the option.
  auto number = [&](const std::string& k, const char* v, int lo, int hi) {
    char* end = nullptr;
    const long x = std::strtol(v, &end, 10);
    if (end == v || *end != '\0' || x < lo || x > hi)
      usage(k + ": expected a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) +
            ", found '" + v + "'");
    return static_cast<int>(x);
  };
  for (int i = 1; i < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h") {
      std::printf(kUsage, argv[0]);
      std::exit(0);
    }
    if (i + 1 >= argc) usage(k + ": missing value");
    const char* v = argv[i + 1];
    if (k == "--max-exp") o.max_exp = number(k, v, 0, 8);
    else if (k == "--min-exp") o.min_exp = number(k, v, 0, 8);
    else if (k == "--repeats") o.repeats = number(k, v, 1, 1000);
    else if (k == "--rays-side") o.rays_side = number(k, v, 1, 100000);
    else if (k == "--gp3-max-exp") o.gp3_max_exp = number(k, v, 0, 8);
    else if (k == "--bpa-max-exp") o.bpa_max_exp = number(k, v, 0, 8);
    else if (k == "--tasks") o.tasks = v;
    else usage("unknown option " + k);
  }
  return o;
}

/// Grid side n of the seabed mesh with ~size triangles: 2 (n − 1)² ≈ size.
inline int seabed_side(double size) { return static_cast<int>(std::lround(std::sqrt(size / 2.0))) + 1; }

}  // namespace aimpath::bench
