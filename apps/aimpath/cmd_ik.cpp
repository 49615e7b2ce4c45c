// aimpath ik: the timed tool trajectory (TIMED.json) turned into joint motion for the arm
// (IK per sample, continuous branch), validated before anything is written: every sample
// reachable, q, q̇, q̈ within limits, finite, time increasing, the first sample at --current.
// --slow-down times the path anew under the joints' velocity and acceleration limits: the
// tool at the requested speed wherever the arm allows, slower only where it must, and the
// report names those stretches and the limit that holds each. The tool comes down onto the
// path's first point along its approach axis from --approach metres off, and backs off the
// same way after the last, part of the motion (each JOINTS.json sample names its phase).
// Every sample is checked against the vehicle's hull (--hull, the Table 1 box by default) and,
// with --surface, the scan, keeping --clearance (docs/safety.md); --transit-from adds
// transits from there to the path and back to stow.
#include <memory>
#include <string>
#include <vector>

#include "aimpath/arm/validation.hpp"
#include "aimpath/collision/transit.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/operation/documents.hpp"
#include "aimpath/operation/operation.hpp"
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
  double approach = arm::ApproachOptions{}.standoff;
  double approach_speed = 0.0;
  std::string output_path;
  std::string csv_path;
  CollisionArgs collision;
  std::string transit_from;
  std::string stow;
};

// The collision options as the operation takes them: the hull box by default; none at
// all only with --hull none and neither --surface nor --transit-from (unsafe, said so).
void set_collision(const IkArgs& args, operation::ArmSetup& arm) {
  arm.collision = obstacles(args.collision);
  if (!arm.collision && !args.transit_from.empty()) {  // transits keep the joint limits at least
    arm.collision = collision::Obstacles{};
    arm.collision->clearance = args.collision.clearance;
  }
  if (args.transit_from.empty()) return;
  const std::size_t dof = arm.model->dof();
  const auto joints = [&](const std::string& text, const std::string& option) {
    const std::vector<double> q = parse_numbers(text, option);
    if (q.size() != dof)
      throw UsageError(option + ": expected " + std::to_string(dof) + " joint values for arm '" + arm.model->name +
                       "', got " + std::to_string(q.size()));
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())));
  };
  Eigen::VectorXd stow;
  if (!args.stow.empty()) {
    stow = joints(args.stow, "--stow");
  } else if (arm.model->name == arm::paper_arm().name && dof == arm::paper_arm().dof()) {
    stow = collision::paper_arm_stow();
  } else {
    throw UsageError("--transit-from: arm '" + arm.model->name + "' has no stow pose: give --stow \"q1 ... qn\"");
  }
  if (args.transit_from == "stow") {
    arm.transit_from = stow;
  } else if (args.transit_from == "current") {
    if (!arm.solve.q_current) throw UsageError("--transit-from current: needs --current");
    arm.transit_from = *arm.solve.q_current;
  } else {
    arm.transit_from = joints(args.transit_from, "--transit-from");
  }
  arm.transit_back = stow;
}

int run_ik(const IkArgs& args) {
  check_outputs({{"timed", args.timed_path}, {"--arm", args.arm.urdf_path}, {"--surface", args.collision.surface_path}},
                {{"-o", args.output_path}, {"--csv", args.csv_path}});
  operation::ArmSetup arm;
  arm.X_VB = parse_mount(args.arm.mount);
  arm.model = std::make_shared<const arm::ArmModel>(load_arm(args.arm));
  arm.validation.current_tolerance = args.current_tolerance;
  arm.slow_down = args.slow_down;
  arm.approach.standoff = args.approach;
  arm.approach.speed = args.approach_speed;
  if (!args.current.empty()) {
    const std::vector<double> q = parse_numbers(args.current, "--current");
    if (q.size() != arm.model->dof())
      throw UsageError("--current: expected " + std::to_string(arm.model->dof()) + " joint values for arm '" +
                       arm.model->name + "', got " + std::to_string(q.size()));
    arm.solve.q_current = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
    arm.validation.q_current = arm.solve.q_current;
  }
  set_collision(args, arm);
  operation::Operation op;
  ProgressPrinter printer(op);  // stderr, for steps over a second (--quiet: none)
  op.set_arm(std::move(arm));
  require(op.load_timed(args.timed_path));
  const operation::Result solved = require(op.solve());  // not valid: nothing written
  const operation::Joints& joints = *op.joints();

  std::vector<std::pair<std::string, std::string>> outputs;
  outputs.emplace_back(args.output_path, operation::joints_json(joints));
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, operation::joints_csv(joints));
  write_all(outputs);  // all or nothing
  print_report(solved);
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
                "Time the path under the joint velocity and acceleration limits: the requested speed "
                "wherever the arm allows, slower only where it must; stderr says where and which limit");
  app->add_option("--approach", args->approach,
                  "Approach and retreat: the tool comes down onto the first point along its approach axis "
                  "from this far off and backs off as far after the last, m (0: the path alone)")
      ->capture_default_str()
      ->check(non_negative_finite());
  app->add_option("--approach-speed", args->approach_speed,
                  "Tool speed of the approach and retreat, m/s, at most the trajectory's (default: the trajectory's)")
      ->check(positive_finite());
  add_collision_options(app, args->collision, "every sample");
  app->add_option("--transit-from", args->transit_from,
                  "Add collision-free transits: from stow, current (--current) or \"q1 ... qn\" to the path's "
                  "first sample, and from its last back to stow (RRT-Connect in joint space, seeded)");
  app->add_option("--stow", args->stow,
                  "The arm's stow pose \"q1 ... qn\" (rad; default for the paper's arm: 0 -150 150 0 0 deg)");
  app->add_option("-o,--output", args->output_path, "JOINTS.json to write")->required()->check(output_file());
  app->add_option("--csv", args->csv_path, "Also write the joint samples as CSV (MATLAB/Simulink)")->check(output_file());
  return Command{app, [args]() -> int { return run_ik(*args); }};
}

}  // namespace aimpath::cli
