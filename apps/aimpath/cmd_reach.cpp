// aimpath reach: which planned points (TRAJ.json) the arm can reach from where the vehicle
// is, and by how much it misses the others — the operator's check before execution.
// Summary on stderr; the report (aimpath.reach/1) on stdout or -o, optional CSV.
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/reach.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "arm_options.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct ReachArgs {
  std::string trajectory_path;
  ArmArgs arm;
  std::string output_path;
  std::string csv_path;
};

int run_reach(const ReachArgs& args) {
  const Iso3 X_VB = parse_mount(args.arm.mount);
  const arm::ArmModel model = load_arm(args.arm);
  const path::TrajectoryDocument document = path::read_trajectory_json(args.trajectory_path);
  if (document.trajectory.points.empty())
    throw InputError(args.trajectory_path + ": points: the trajectory has no points");
  const arm::ReachReport report = arm::check_reach(model, X_VB, document.trajectory);
  const std::string json = arm::reach_to_json(model, X_VB, report);

  std::vector<std::pair<std::string, std::string>> outputs;
  if (!args.output_path.empty()) outputs.emplace_back(args.output_path, json);
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, arm::reach_to_csv(report));
  write_all(outputs);  // all or nothing
  if (args.output_path.empty()) std::cout << json << std::flush;
  std::ostringstream summary;
  summary.precision(1);
  summary << std::fixed << "reach: " << report.reachable << " of " << report.points.size()
          << " planned points reachable by " << model.name;
  if (report.reachable < report.points.size()) {
    summary << "; first unreachable: point " << report.first_unreachable << ", largest miss "
            << report.max_miss * 1e3 << " mm";
  }
  summary << '\n';
  std::cerr << summary.str();
  print_written(outputs);
  std::cerr << std::flush;
  return kExitOk;
}

}  // namespace

Command make_reach_command(CLI::App& parent) {
  auto args = std::make_shared<ReachArgs>();
  CLI::App* app = parent.add_subcommand(
      "reach", "Which planned points the arm can reach from where the vehicle is, and the miss of the others");
  app->add_option("trajectory", args->trajectory_path, "TRAJ.json from `aimpath plan`")->required();
  add_arm_options(app, args->arm);
  app->add_option("-o,--output", args->output_path, "Write the report here instead of stdout");
  app->add_option("--csv", args->csv_path, "Also write the per-point report as CSV");
  return Command{app, [args]() -> int { return run_reach(*args); }};
}

}  // namespace aimpath::cli
