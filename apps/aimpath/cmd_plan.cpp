// aimpath plan: targets (camera rays) + a surface (cloud or mesh) to a tool trajectory
// (paper §3–5) by the operation stage, written as TRAJ.json (and optionally CSV and an SVG
// picture); the mode, why it was chosen and the quality report go to stderr. Files are
// written only once everything has succeeded.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aimpath/cloud/normals.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/operation/documents.hpp"
#include "aimpath/operation/operation.hpp"
#include "aimpath/path/planner.hpp"
#include "aimpath/path/targets_io.hpp"
#include "aimpath/surface/plane_fit.hpp"
#include "cli_common.hpp"
#include "mesher_args.hpp"

namespace aimpath::cli {
namespace {

struct PlanArgs {
  std::string surface_path;
  std::string targets_path;
  std::string mode = "auto";
  std::string template_expression;
  std::string template_points;
  std::optional<double> template_length;
  double step = 0.0;
  std::string orientation = "surface";
  double normal_radius = 0.0;                  // 0: automatic
  std::optional<double> smooth_radius;         // unset: kDefaultSmoothRadius
  double tool_radius = cloud::kDefaultToolRadius;
  double standoff = 0.0;
  bool bridge_gaps = false;
  bool skip_off_surface = false;
  double flat_rms = surface::PlaneFitOptions{}.flat_rms;
  MesherArgs mesher;  // for a cloud SURFACE
  std::string transform;
  bool level = false;
  std::string targets_frame = "vehicle";
  std::string output_path;
  std::string csv_path;
  std::string svg_path;
};

path::Orientation parse_orientation(const std::string& text) {
  if (text == "surface") return path::Orientation::kSurface;
  if (text == "smooth") return path::Orientation::kSmooth;
  return path::Orientation::kFace;  // CLI11 admits only the three names
}

int run_plan(const PlanArgs& args) {
  check_outputs({{"--surface", args.surface_path}, {"--targets", args.targets_path},
                 {"--template-points", args.template_points}},
                {{"-o", args.output_path}, {"--csv", args.csv_path}, {"--svg", args.svg_path}});
  const path::PlanMode mode = *path::plan_mode_from_string(args.mode);
  const bool has_template = !args.template_expression.empty() || !args.template_points.empty();
  if (mode == path::PlanMode::kTemplate && !has_template)
    throw UsageError("plan: --mode template needs --template EXPR or --template-points FILE.csv");
  if (mode != path::PlanMode::kTemplate && has_template)
    throw UsageError("plan: --template/--template-points apply to --mode template only");
  if (mode != path::PlanMode::kTemplate && (args.skip_off_surface || args.template_length))
    throw UsageError("plan: --skip-off-surface and --template-length apply to --mode template only");
  if (args.mesher.any_given() && io::is_mesh_file(args.surface_path))
    throw UsageError("plan: the mesher options (--method, --max-edge, --voxel, --outliers, --view, --sensor, "
                     "--discontinuity) apply to a cloud --surface, not to the mesh " + args.surface_path);
  // A bad mesher option is a usage error before any file is read.
  const surface::MeshOptions mesher = mesher_options(args.mesher);

  operation::PlanOptions options;
  options.mode = mode;
  options.step = args.step;
  options.orientation = parse_orientation(args.orientation);
  options.standoff = args.standoff;
  options.bridge_gaps = args.bridge_gaps;
  options.skip_off_surface = args.skip_off_surface;
  options.template_length = args.template_length;
  // Cheap checks first: the targets and the template, before the surface is read and meshed.
  if (!args.template_expression.empty()) {
    path::validate_template_expression(args.template_expression);
    options.template_curve = path::TemplateCurve::from_expression(args.template_expression);
  } else if (!args.template_points.empty()) {
    options.template_curve = path::read_template_points(args.template_points);
  }
  io::LoadOptions load;
  if (!args.transform.empty()) load.X_VS = parse_transform_option(args.transform);
  if (args.targets_frame == "scan" && args.transform.empty() && !args.level)
    throw UsageError("plan: --targets-frame scan moves the targets with the scan; give --transform or --level");
  std::vector<path::Indication> indications = path::read_targets_json(args.targets_path);
  load.X_VS = scan_transform(args.transform, args.level, args.surface_path);
  if (args.targets_frame == "scan")
    for (path::Indication& indication : indications) indication = path::to_vehicle_frame(*load.X_VS, indication);
  operation::Operation op;
  ProgressPrinter printer(op);  // stderr, for steps over a second (--quiet: none)
  op.set_indications(std::move(indications));
  op.set_plan_options(options);
  operation::SurfaceOptions surface;
  surface.mesher = mesher;
  surface.plane_fit.flat_rms = args.flat_rms;
  surface.normal_radius = args.normal_radius;
  surface.smooth_radius = args.smooth_radius;
  surface.tool_radius = args.tool_radius;
  op.set_surface_options(surface);
  require(op.load_scan(args.surface_path, load));
  const operation::Result planned = require(op.plan());
  const operation::Plan& plan = *op.plan_result();

  std::vector<std::pair<std::string, std::string>> outputs;
  outputs.emplace_back(args.output_path, operation::trajectory_json(plan));
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, operation::trajectory_csv(plan));
  if (!args.svg_path.empty()) {
    const std::string title = "aimpath plan: " + path::to_string(plan.result->mode) + " on " +
                              std::filesystem::path(args.surface_path).filename().string() + ", " +
                              std::to_string(plan.result->trajectory.points.size()) + " points";
    outputs.emplace_back(args.svg_path, operation::trajectory_svg(plan, title));
  }
  write_all(outputs);

  print_report(planned);
  print_written(outputs);
  std::cerr << std::flush;
  return kExitOk;
}

}  // namespace

Command make_plan_command(CLI::App& parent) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* app = parent.add_subcommand(
      "plan", "Plan the tool trajectory through the targets on the surface (flat, transect, "
              "template or auto); TRAJ.json, optional CSV and SVG");
  app->add_option("--surface", args->surface_path,
                  "Surface: a cloud (.ply .pcd .xyz .csv .txt; plane-fitted and meshed here) or a "
                  "mesh (.ply with faces, .obj, .stl)")
      ->required();
  app->add_option("--targets", args->targets_path,
                  "TARGETS.json: {\"rays\":[{\"origin\":[x,y,z],\"direction\":[dx,dy,dz]},...]} or "
                  "{\"camera\":{\"position\":[x,y,z],\"pan_tilt_deg\":[[p,t],...]}}")
      ->required();
  app->add_option("--mode", args->mode,
                  "flat (fitted plane, §3) | transect (mesh section, §4) | template (§5) | auto "
                  "(flat when the plane fit is flat, else transect)")
      ->capture_default_str()
      ->check(CLI::IsMember({"flat", "transect", "template", "auto"}));
  auto* expression = app->add_option("--template", args->template_expression,
                                     "Template y = f(x), x in metres from A_1 (muParser syntax, "
                                     "e.g. \"0.05*sin(20*x)\")");
  auto* points = app->add_option("--template-points", args->template_points,
                                 "Template as a CSV of x,y points (metres), used as given");
  expression->excludes(points);
  app->add_option("--template-length", args->template_length,
                  "Template length, metres (default |A_1A_2|)")
      ->check(positive_finite());
  app->add_option("--step", args->step,
                  "Metres between points: flat (default: targets only) and template (default 0.01)")
      ->check(positive_finite());
  app->add_option("--orientation", args->orientation,
                  "Tool approach on a mesh: surface (scan normals at the tool's scale, "
                  "interpolated) | face (triangle normal, the paper) | smooth (mesh vertex normals, "
                  "interpolated)")
      ->capture_default_str()
      ->check(CLI::IsMember({"surface", "face", "smooth"}));
  app->add_option("--normal-radius", args->normal_radius,
                  "Radius of the scan normal fit, metres (default: from the spacing and noise, "
                  "never below --tool-radius)")
      ->check(positive_finite());
  app->add_option("--smooth-radius", args->smooth_radius,
                  "Move the surface onto a local quadratic fit over this radius, metres; 0 = off "
                  "(default: the normal radius with --orientation surface, else off)")
      ->check(CLI::Range(0.0, 1e3));
  app->add_option("--tool-radius", args->tool_radius,
                  "Tool footprint radius, metres: the automatic normal radius stays above it")
      ->capture_default_str()
      ->check(positive_finite());
  app->add_option("--standoff", args->standoff,
                  "Hold the tool this far off the surface (metres, along -a)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e3));
  app->add_flag("--bridge-gaps", args->bridge_gaps,
                "Transect: join interruptions of the surface with straight bridges");
  app->add_flag("--skip-off-surface", args->skip_off_surface,
                "Template: leave out points with no surface below them (reported) instead of failing");
  app->add_option("--flat-rms", args->flat_rms,
                  "auto: flat when the plane fit's RMS residual is at most this, metres")
      ->capture_default_str()
      ->check(positive_finite());
  add_mesher_options(app, args->mesher);
  app->add_option("--transform", args->transform, kTransformHelp);
  app->add_flag("--level", args->level, kLevelHelp);
  app->add_option("--targets-frame", args->targets_frame,
                  "Frame of the TARGETS.json rays: vehicle, or scan (the surface file's frame: moved by "
                  "--transform and --level with the scan)")
      ->capture_default_str()
      ->check(CLI::IsMember({"vehicle", "scan"}));
  app->add_option("-o,--output", args->output_path, "TRAJ.json to write")->required()->check(output_file());
  app->add_option("--csv", args->csv_path, "Also write the points as CSV (MATLAB/Simulink)")->check(output_file());
  app->add_option("--svg", args->svg_path, "Also write a picture (top view and section profile)")->check(output_file());
  return Command{app, [args]() -> int { return run_plan(*args); }};
}

}  // namespace aimpath::cli
