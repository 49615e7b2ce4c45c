// The collision stage at the sizes the goals name: a scanned bottom of 1M triangles (a
// 708 × 708 grid, 3 × 3 m, z = −1.5 m as the demo's bottom, rippled by ±2 cm) under the paper's arm at its
// default mount with the hull of Table 1:
// - building the checker (FCL's OBB+RSS hierarchy of the mesh);
// - the check of a 20,000-sample motion (200 s at 100 Hz) working just above the bottom
//   (7 cm above the bottom's mean) with the tool pointing down, phase path (the tool tip
//   may touch), threads 1 and 2;
// - transits from the stow pose: to the first work pose (the straight line is free), and to
//   a pose whose straight line swings the arm through the bottom (RRT-Connect,
//   shortcutting, timing, the timed samples' check), with the hull and the 1M-triangle
//   bottom;
// - what the arm's links against each other cost: one query of the 8 pairs of link shapes
//   the paper's arm checks, and the 20,000-sample check with those pairs alone (no hull, no
//   scan).
//   build/release/bench/collision/bench_collision --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>

#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/collision/checker.hpp"
#include "aimpath/collision/motion_check.hpp"
#include "aimpath/collision/transit.hpp"

namespace {

using namespace aimpath;
using namespace aimpath::collision;

std::shared_ptr<const TriangleMesh> bottom(int n = 708) {
  auto m = std::make_shared<TriangleMesh>();
  const double x0 = -1.0, y0 = -1.5, step = 3.0 / (n - 1);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = x0 + i * step, y = y0 + j * step;
      m->vertices.emplace_back(x, y, -1.5 + 0.02 * std::sin(7.0 * x) * std::cos(5.0 * y));
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const auto a = static_cast<std::uint32_t>(j * n + i);
      const auto nn = static_cast<std::uint32_t>(n);
      m->faces.push_back(Face{a, a + 1, a + nn + 1});
      m->faces.push_back(Face{a, a + nn + 1, a + nn});
    }
  return m;
}

Obstacles obstacles() {
  static const std::shared_ptr<const TriangleMesh> mesh = bottom();
  Obstacles o;
  o.hull_box = paper_hull();
  o.surface = mesh;
  return o;
}

const Checker& checker() {
  static const Checker c(arm::paper_arm(), arm::default_mount(), obstacles());
  return c;
}

// A lawnmower-ish sweep 5 cm above the bottom, the tool pointing down, solved by IK.
std::vector<arm::JointSample> work_motion(std::size_t count) {
  std::vector<arm::JointSample> out;
  Eigen::VectorXd seed(5);
  seed << 0.0, -0.9, 1.4, 0.0, 1.0;  // the elbow below the upper arm, clear of the hull
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) / 100.0;
    const double x = 0.8 + 0.15 * std::sin(0.05 * t), y = 0.3 * std::sin(0.031 * t);
    arm::IkTarget target;
    target.p_VT = Vec3(x, y, -1.43);
    target.a = -Vec3::UnitZ();
    target.n = Vec3::UnitX();
    const arm::IkSolution r = arm::solve_ik(arm::paper_arm(), arm::default_mount(), target, seed);
    arm::JointSample s;
    s.t = t;
    s.q = r.q;
    seed = r.q;
    out.push_back(s);
  }
  return out;
}

void BM_BuildChecker1MTriangles(benchmark::State& state) {
  const Obstacles o = obstacles();
  for (auto _ : state) {
    Checker c(arm::paper_arm(), arm::default_mount(), o);
    benchmark::DoNotOptimize(c);
  }
  state.counters["triangles"] = static_cast<double>(o.surface->faces.size());
}
BENCHMARK(BM_BuildChecker1MTriangles)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_CheckMotion20kSamples(benchmark::State& state) {
  const Checker& c = checker();
  static const std::vector<arm::JointSample> samples = work_motion(20000);
  const Phase phase = Phase::kPath;
  MotionCheckOptions options;
  options.threads = static_cast<unsigned>(state.range(0));
  MotionCheck check;
  for (auto _ : state) check = check_motion(c, samples, std::span<const Phase>(&phase, 1), options);
  state.counters["queries"] = static_cast<double>(check.queries);
  state.counters["clearance_mm"] = check.closest ? check.closest->clearance.distance * 1e3 : -1;
  state.counters["self_mm"] = check.closest_self ? check.closest_self->clearance.distance * 1e3 : -1;
  state.counters["free"] = check.collision_free();
}
BENCHMARK(BM_CheckMotion20kSamples)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The same motion checked for the links against each other only.
void BM_CheckMotion20kSamplesSelfOnly(benchmark::State& state) {
  static const Checker c(arm::paper_arm(), arm::default_mount(), Obstacles{});
  static const std::vector<arm::JointSample> samples = work_motion(20000);
  const Phase phase = Phase::kPath;
  MotionCheckOptions options;
  options.threads = 1;
  MotionCheck check;
  for (auto _ : state) check = check_motion(c, samples, std::span<const Phase>(&phase, 1), options);
  state.counters["queries"] = static_cast<double>(check.queries);
  state.counters["self_mm"] = check.closest_self ? check.closest_self->clearance.distance * 1e3 : -1;
}
BENCHMARK(BM_CheckMotion20kSamplesSelfOnly)->Unit(benchmark::kMillisecond);

// One query of the self pairs alone (8 pairs of link shapes, each by FCL's two GJK solvers).
void BM_SelfQuery(benchmark::State& state) {
  const Checker& c = checker();
  static const std::vector<arm::JointSample> samples = work_motion(200);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.query(samples[i].q, Phase::kTransit, Pairs::kSelf));
    i = (i + 1) % samples.size();
  }
}
BENCHMARK(BM_SelfQuery)->Unit(benchmark::kMicrosecond);

void BM_SingleQuery(benchmark::State& state) {
  const Checker& c = checker();
  static const std::vector<arm::JointSample> samples = work_motion(200);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.query(samples[i].q, Phase::kTransit));
    i = (i + 1) % samples.size();
  }
}
BENCHMARK(BM_SingleQuery)->Unit(benchmark::kMicrosecond);

void BM_TransitStowToWork(benchmark::State& state) {
  const Checker& c = checker();
  static const std::vector<arm::JointSample> work = work_motion(1);
  Transit t;
  for (auto _ : state) t = plan_transit(c, paper_arm_stow(), work[0].q);
  state.counters["direct"] = t.direct;
  state.counters["waypoints"] = static_cast<double>(t.waypoints.size());
  state.counters["duration_s"] = t.duration;
}
BENCHMARK(BM_TransitStowToWork)->Unit(benchmark::kMillisecond);

// From the stow pose to the upper arm level under the hull and the forearm pointing down:
// the straight joint-space line swings the stretched arm through the bottom, so RRT-Connect
// searches.
void BM_TransitAroundTheBottom(benchmark::State& state) {
  const Checker& c = checker();
  Eigen::VectorXd goal(5);
  goal << 0.0, 0.0, -1.5, 0.0, 0.0;
  TransitOptions options;
  options.simplify_rounds = static_cast<int>(state.range(0));
  options.max_plan_time = 10.0;
  Transit t;
  for (auto _ : state) t = plan_transit(c, paper_arm_stow(), goal, options);
  state.counters["direct"] = t.direct;
  state.counters["waypoints"] = static_cast<double>(t.waypoints.size());
  state.counters["duration_s"] = t.duration;
  state.counters["clearance_mm"] = t.check.closest ? t.check.closest->clearance.distance * 1e3 : -1;
}
BENCHMARK(BM_TransitAroundTheBottom)->Arg(0)->Arg(5)->Arg(20)->Unit(benchmark::kMillisecond);  // shortcut rounds

}  // namespace
