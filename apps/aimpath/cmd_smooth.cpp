// aimpath smooth: the planned trajectory (TRAJ.json) smoothed by a cubic B-spline within a
// tolerance and timed at a constant tool speed with acceleration limits, sampled at the
// controller rate (paper §6); TIMED.json and optionally CSV. Nothing is written on failure.
#include <memory>
#include <string>

#include "aimpath/motion/smooth.hpp"
#include "aimpath/motion/timing.hpp"
#include "aimpath/operation/documents.hpp"
#include "aimpath/operation/operation.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct SmoothArgs {
  std::string trajectory_path;
  double speed = 0.0;
  double accel = motion::TimingOptions{}.accel;
  double rate = motion::TimingOptions{}.rate;
  double jerk = 0.0;
  double tolerance = motion::SmoothOptions{}.tolerance;
  std::string output_path;
  std::string csv_path;
};

int run_smooth(const SmoothArgs& args) {
  check_outputs({{"trajectory", args.trajectory_path}}, {{"-o", args.output_path}, {"--csv", args.csv_path}});
  operation::Operation op;
  ProgressPrinter printer(op);  // stderr, for steps over a second (--quiet: none)
  require(op.load_trajectory(args.trajectory_path));
  operation::MotionOptions options;
  options.smooth.tolerance = args.tolerance;
  options.timing.speed = args.speed;
  options.timing.accel = args.accel;
  options.timing.rate = args.rate;
  options.timing.jerk = args.jerk;
  op.set_motion_options(options);
  const operation::Result smoothed = require(op.smooth());
  const motion::TimedTrajectory& timed = op.timed()->timed;

  std::vector<std::pair<std::string, std::string>> outputs;
  outputs.emplace_back(args.output_path, operation::timed_json(timed));
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, operation::timed_csv(timed));
  write_all(outputs);  // all or nothing
  print_report(smoothed);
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
                  "Limit on the magnitude of the tool's acceleration, m/s^2 (tangential and centripetal together)")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("--rate", args->rate, "Controller sample rate, Hz")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("--jerk", args->jerk,
                  "Limit on the magnitude of the tool's jerk vector |d^3p/dt^3|, m/s^3 (tangential and centripetal "
                  "together: an S-curve, slower in curves; 0 or default: none)")
      ->check(non_negative_finite());
  app->add_option("--tolerance", args->tolerance,
                  "Largest distance between the spline and the planned path, metres")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("-o,--output", args->output_path, "TIMED.json to write")->required()->check(output_file());
  app->add_option("--csv", args->csv_path, "Also write the samples as CSV (MATLAB/Simulink)")->check(output_file());
  return Command{app, [args]() -> int { return run_smooth(*args); }};
}

}  // namespace aimpath::cli
