// Timing for the benchmarks that time themselves (bench/raycast, bench/peers): process CPU
// time (what a dedicated core would take: the machine may be shared) and wall time (what
// a multi-threaded run takes), each the best over a few runs.
#pragma once

#include <algorithm>
#include <chrono>
#include <ctime>
#include <functional>

namespace aimpath::bench {

inline double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Timing {
  double cpu = 1e300;   // seconds
  double wall = 1e300;  // seconds
};

/// The least CPU time and the least wall time, each over `repeats` (>= 1) runs of f.
inline Timing best_of(int repeats, const std::function<void()>& f) {
  Timing best;
  for (int r = 0; r < std::max(1, repeats); ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    f();
    best.cpu = std::min(best.cpu, cpu_seconds() - c0);
    best.wall = std::min(best.wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

}  // namespace aimpath::bench
