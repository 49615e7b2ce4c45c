// aimpath reach: which planned points (TRAJ.json) the arm can reach from where the vehicle
// is, and by how much it misses the others — the operator's check before execution.
// Summary on stderr; the report (aimpath.reach/1) on stdout or -o, optional CSV and picture.
// --place searches where the vehicle should hover instead (a move within --bounds from
// which every point is reachable with margins) and says it in the report and in words;
// --moved writes the trajectory as seen from there, for reach, smooth and ik as they are. The
// hover pose keeps the arm clear of the hull (--hull, the Table 1 box by default) and, with
// --surface, the scan at every point, and the whole motion from it (smoothed, timed at
// --speed, --slow-down as ik's, approach and retreat) is verified as ik would check it.
#include <algorithm>
#include <cmath>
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
  bool place = false;
  std::string moved_path;
  std::string bounds = "1 0.5 0.3 30";
  double min_manipulability = arm::PlaceOptions{}.min_manipulability;
  double limit_margin_deg = arm::PlaceOptions{}.limit_margin * 180.0 / M_PI;
  double approach = arm::PlaceOptions{}.standoff;
  double speed = motion::TimingOptions{}.speed;
  bool slow_down = false;
  CollisionArgs collision;
};

int run_reach(const ReachArgs& args) {
  check_outputs({{"trajectory", args.trajectory_path}, {"--arm", args.arm.urdf_path}, {"--surface", args.collision.surface_path}},
                {{"-o", args.output_path}, {"--csv", args.csv_path}, {"--svg", args.svg_path}, {"--moved", args.moved_path}});
  operation::Operation op;
  ProgressPrinter printer(op);  // stderr, for steps over a second (--quiet: none)
  operation::ArmSetup arm;
  arm.X_VB = parse_mount(args.arm.mount);
  arm.model = std::make_shared<const arm::ArmModel>(load_arm(args.arm));
  if (args.place) {
    arm.collision = obstacles(args.collision);
    arm.slow_down = args.slow_down;
    operation::MotionOptions motion;
    motion.timing.speed = args.speed;
    op.set_motion_options(motion);
  }
  op.set_arm(arm);
  if (!args.moved_path.empty() && !args.place) throw UsageError("--moved: needs --place");
  if (args.slow_down && !args.place) throw UsageError("--slow-down: needs --place");
  arm::PlaceOptions place;
  if (args.place) {
    const std::vector<double> b = parse_numbers(args.bounds, "--bounds");
    if (b.size() != 4 || *std::min_element(b.begin(), b.end()) < 0.0)
      throw UsageError("--bounds: expected \"x y z yaw\" (4 numbers >= 0: m, m, m, deg), got '" + args.bounds + "'");
    place.bounds = arm::PlaceBounds{b[0], b[1], b[2], b[3] * M_PI / 180.0};
    place.min_manipulability = args.min_manipulability;
    place.limit_margin = args.limit_margin_deg * M_PI / 180.0;
    place.standoff = args.approach;
  }
  require(op.load_trajectory(args.trajectory_path));
  const operation::Result reached = require(args.place ? op.place(place) : op.reach());
  const operation::Reach& reach = *op.reach_result();
  const std::string json = operation::reach_json(reach);

  std::vector<std::pair<std::string, std::string>> outputs;
  if (!args.moved_path.empty())
    outputs.emplace_back(args.moved_path, operation::moved_trajectory_json(*op.plan_result(), reach.place->X_VVm));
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
  app->add_flag("--place", args->place,
                "Search where the vehicle should hover: the move (x, y, z, yaw within --bounds, in the vehicle "
                "frame now) from which every point is reachable, away from joint limits and singularities");
  app->add_option("--moved", args->moved_path,
                  "With --place: write the trajectory as seen from the moved vehicle (TRAJ.json)")
      ->check(output_file());
  app->add_option("--bounds", args->bounds,
                  "With --place: the largest move, \"x y z yaw\" (m, m, m, deg; each way, 0 keeps it)")
      ->capture_default_str();
  app->add_option("--min-manipulability", args->min_manipulability,
                  "With --place: the least smallest singular value of the task Jacobian at every point "
                  "(position rows m/rad, approach rows rad/rad)")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("--limit-margin", args->limit_margin_deg,
                  "With --place: how far every revolute joint stays inside its limits, deg")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("--approach", args->approach,
                  "With --place: the approach and retreat distance along a (as ik --approach): the standoff "
                  "points are reached too, m")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--speed", args->speed,
                  "With --place: the tool speed the pose's whole motion is verified at (the path smoothed and "
                  "timed as smooth does, m/s)")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_flag("--slow-down", args->slow_down,
                "With --place: verify the whole motion timed as ik --slow-down times it (slower only where the "
                "joint limits ask)");
  add_collision_options(app, args->collision, "with --place, the arm at every point and along the whole motion");
  return Command{app, [args]() -> int { return run_reach(*args); }};
}

}  // namespace aimpath::cli
