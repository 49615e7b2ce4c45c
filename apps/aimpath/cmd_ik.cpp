// aimpath ik: the timed tool trajectory (TIMED.json) turned into joint motion for the arm
// (IK per sample, continuous branch), validated before anything is written: every sample
// reachable, q, q̇, q̈ within limits, finite, time increasing, the first sample at --current.
// --slow-down lowers the speed until the velocity and acceleration limits hold.
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/validation.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "arm_options.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct IkArgs {
  std::string timed_path;
  ArmArgs arm;
  std::string current;
  double current_tolerance = arm::ValidationOptions{}.current_tolerance;
  bool slow_down = false;
  std::string output_path;
  std::string csv_path;
};

int run_ik(const IkArgs& args) {
  const Iso3 X_VB = parse_mount(args.arm.mount);
  const arm::ArmModel model = load_arm(args.arm);
  arm::SolveOptions solve;
  arm::ValidationOptions validation;
  validation.current_tolerance = args.current_tolerance;
  if (!args.current.empty()) {
    const std::vector<double> q = parse_numbers(args.current, "--current");
    if (q.size() != model.dof())
      throw UsageError("--current: expected " + std::to_string(model.dof()) + " joint values for arm '" +
                       model.name + "', got " + std::to_string(q.size()));
    solve.q_current = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
    validation.q_current = solve.q_current;
  }
  const motion::TimedTrajectory timed = motion::read_timed_json(args.timed_path);

  arm::SlowDownResult result;
  if (args.slow_down) {
    result = arm::slow_down(model, X_VB, timed, solve);
  } else {
    result.timed = timed;
    result.joints = arm::solve_joint_trajectory(model, X_VB, timed, solve);
  }
  arm::validate(model, result.joints, validation);  // ProcessingError: nothing written

  std::vector<std::pair<std::string, std::string>> outputs;
  outputs.emplace_back(args.output_path,
                       arm::joints_to_json(model, X_VB, result.joints, result.factor, result.timed.timing.speed));
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, arm::joints_to_csv(result.joints));
  write_all(outputs);  // all or nothing
  double max_p = 0, max_a = 0, max_r = 0;
  for (const auto& s : result.joints.samples) {
    max_p = std::max(max_p, s.position_error);
    max_a = std::max(max_a, s.approach_error);
    max_r = std::max(max_r, s.roll_residual);
  }
  std::ostringstream summary;
  summary.precision(3);
  summary << std::fixed << "ik: arm " << model.name << " (" << model.dof() << " joints, task "
          << (model.dof() >= 6 ? "full pose" : "position + approach") << "), " << result.joints.samples.size()
          << " samples, " << result.timed.duration() << " s; tool error max " << max_p * 1e3 << " mm, approach max "
          << max_a * 180 / M_PI << " deg, roll residual max " << max_r * 180 / M_PI << " deg\n";
  if (args.slow_down)
    summary << "slow-down: speed x " << result.factor << " (" << result.timed.timing.speed << " m/s)\n";
  summary << "valid: every sample reachable, joints within position, velocity and acceleration limits\n";
  std::cerr << summary.str();
  print_written(outputs);
  std::cerr << std::flush;
  return kExitOk;
}

}  // namespace

Command make_ik_command(CLI::App& parent) {
  auto args = std::make_shared<IkArgs>();
  CLI::App* app = parent.add_subcommand(
      "ik", "Joint motion of the arm for a timed trajectory (IK, validation; JOINTS.json, optional CSV)");
  app->add_option("timed", args->timed_path, "TIMED.json from `aimpath smooth`")->required();
  add_arm_options(app, args->arm);
  app->add_option("--current", args->current,
                  "The arm's joints now, \"q1 ... qn\" (rad): the first sample must match them");
  app->add_option("--current-tolerance", args->current_tolerance,
                  "Largest difference of the first sample from --current, per joint (rad)")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_flag("--slow-down", args->slow_down,
                "Lower the speed until the joint velocity and acceleration limits hold");
  app->add_option("-o,--output", args->output_path, "JOINTS.json to write")->required();
  app->add_option("--csv", args->csv_path, "Also write the joint samples as CSV (MATLAB/Simulink)");
  return Command{app, [args]() -> int { return run_ik(*args); }};
}

}  // namespace aimpath::cli
