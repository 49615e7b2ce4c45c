// aimpath reach: which planned points (TRAJ.json) the arm can reach from where the vehicle
// is, and by how much it misses the others — the operator's check before execution.
// Summary on stderr; the report (aimpath.reach/1) on stdout or -o, optional CSV and picture.
#include <iostream>
#include <memory>
#include <string>

#include "aimpath/operation/documents.hpp"
#include "aimpath/operation/operation.hpp"
#include "arm_options.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct ReachArgs {
  std::string trajectory_path;
  ArmArgs arm;
  std::string output_path;
  std::string csv_path;
  std::string svg_path;
};

int run_reach(const ReachArgs& args) {
  check_outputs({{"trajectory", args.trajectory_path}, {"--arm", args.arm.urdf_path}},
                {{"-o", args.output_path}, {"--csv", args.csv_path}, {"--svg", args.svg_path}});
  operation::Operation op;
  ProgressPrinter printer(op);  // stderr, for steps over a second (--quiet: none)
  operation::ArmSetup arm;
  arm.X_VB = parse_mount(args.arm.mount);
  arm.model = std::make_shared<const arm::ArmModel>(load_arm(args.arm));
  op.set_arm(arm);
  require(op.load_trajectory(args.trajectory_path));
  const operation::Result reached = require(op.reach());
  const operation::Reach& reach = *op.reach_result();
  const std::string json = operation::reach_json(reach);

  std::vector<std::pair<std::string, std::string>> outputs;
  if (!args.output_path.empty()) outputs.emplace_back(args.output_path, json);
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, operation::reach_csv(reach));
  if (!args.svg_path.empty()) {
    const std::string title = "aimpath reach: " + args.trajectory_path + ", " +
                              std::to_string(reach.report.reachable) + " of " +
                              std::to_string(reach.report.points.size()) + " points reachable";
    outputs.emplace_back(args.svg_path, operation::trajectory_svg(*op.plan_result(), title, &reach));
  }
  write_all(outputs);  // all or nothing
  if (args.output_path.empty()) std::cout << json << std::flush;
  print_report(reached);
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
  app->add_option("-o,--output", args->output_path, "Write the report here instead of stdout")->check(output_file());
  app->add_option("--csv", args->csv_path, "Also write the per-point report as CSV")->check(output_file());
  app->add_option("--svg", args->svg_path, "Also write a picture of the path coloured by reach (top view and profile)")
      ->check(output_file());
  return Command{app, [args]() -> int { return run_reach(*args); }};
}

}  // namespace aimpath::cli
