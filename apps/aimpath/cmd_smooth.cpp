// aimpath smooth: the planned trajectory (TRAJ.json) smoothed by a cubic B-spline within a
// tolerance and timed at a constant tool speed with acceleration limits, sampled at the
// controller rate (paper §6); TIMED.json and optionally CSV. Nothing is written on failure.
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "aimpath/motion/timing.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct SmoothArgs {
  std::string trajectory_path;
  double speed = 0.0;
  double accel = motion::TimingOptions{}.accel;
  double rate = motion::TimingOptions{}.rate;
  double tolerance = motion::SmoothOptions{}.tolerance;
  std::string output_path;
  std::string csv_path;
};

int run_smooth(const SmoothArgs& args) {
  const path::TrajectoryDocument document = path::read_trajectory_json(args.trajectory_path);
  if (document.trajectory.points.empty())
    throw InputError(args.trajectory_path + ": points: the trajectory has no points");
  motion::SmoothOptions smooth;
  smooth.tolerance = args.tolerance;
  motion::SmoothPath smoothed;
  try {
    smoothed = motion::smooth_path(document.trajectory, smooth);
  } catch (const InputError& e) {
    throw InputError(args.trajectory_path + ": " + e.what());
  }
  motion::TimingOptions timing;
  timing.speed = args.speed;
  timing.accel = args.accel;
  timing.rate = args.rate;
  const motion::TimedTrajectory timed = motion::time_path(smoothed, timing);

  std::vector<std::pair<std::string, std::string>> outputs;
  outputs.emplace_back(args.output_path, motion::timed_to_json(timed));
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, motion::timed_to_csv(timed));
  write_all(outputs);  // all or nothing
  std::ostringstream summary;
  summary.precision(3);
  summary << std::fixed << "smooth: " << document.trajectory.points.size() << " points ("
          << smoothed.duplicates_removed << " duplicates merged), length " << timed.length
          << " m, deviation max " << timed.max_deviation * 1e3 << " mm (tolerance "
          << args.tolerance * 1e3 << " mm), approach smoothed by max "
          << timed.max_approach_deviation * 180.0 / M_PI << " deg\n"
          << "timing: " << timed.samples.size() << " samples at " << args.rate << " Hz, duration "
          << timed.duration() << " s, speed " << args.speed << " m/s, accel " << args.accel
          << " m/s^2\n";
  std::cerr << summary.str();
  print_written(outputs);
  std::cerr << std::flush;
  return kExitOk;
}

}  // namespace

Command make_smooth_command(CLI::App& parent) {
  auto args = std::make_shared<SmoothArgs>();
  CLI::App* app = parent.add_subcommand(
      "smooth", "Smooth the planned trajectory with a cubic B-spline and time it at a constant "
                "tool speed (TIMED.json, optional CSV)");
  app->add_option("trajectory", args->trajectory_path, "TRAJ.json from `aimpath plan`")->required();
  app->add_option("--speed", args->speed, "Tool speed along the path, m/s")
      ->required()
      ->check(positive_finite());
  app->add_option("--accel", args->accel,
                  "Acceleration limit, m/s^2 (tangential at start/stop, centripetal in curves)")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("--rate", args->rate, "Controller sample rate, Hz")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("--tolerance", args->tolerance,
                  "Largest distance between the spline and the planned path, metres")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("-o,--output", args->output_path, "TIMED.json to write")->required();
  app->add_option("--csv", args->csv_path, "Also write the samples as CSV (MATLAB/Simulink)");
  return Command{app, [args]() -> int { return run_smooth(*args); }};
}

}  // namespace aimpath::cli
