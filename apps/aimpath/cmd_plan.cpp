// aimpath plan: targets (camera rays) + a surface (cloud or mesh) to a tool trajectory
// (paper §3–5), written as TRAJ.json (and optionally CSV and an SVG picture); the mode,
// why it was chosen and the quality report go to stderr. Files are written only once
// everything has succeeded.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aimpath/cloud/normals.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/path/planner.hpp"
#include "aimpath/path/targets_io.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "aimpath/surface/mesher.hpp"
#include "aimpath/surface/plane_fit.hpp"
#include "cli_common.hpp"
#include "mesher_args.hpp"
#include "plan_output.hpp"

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
  std::string output_path;
  std::string csv_path;
  std::string svg_path;
};

// The surface as the planner needs it for the mode: the plane fit where the mode (or
// auto's decision) needs one, the mesh where it needs one; nothing computed in vain.
struct LoadedSurface {
  std::optional<surface::PlaneFit> plane_fit;
  std::shared_ptr<const path::MeshSurface> mesh;
};

PointCloud cloud_of(const std::vector<Vec3>& points) {
  PointCloud cloud;
  cloud.points = points;
  cloud.width = points.size();
  return cloud;
}

path::Orientation parse_orientation(const std::string& text) {
  if (text == "surface") return path::Orientation::kSurface;
  if (text == "smooth") return path::Orientation::kSmooth;
  return path::Orientation::kFace;  // CLI11 admits only the three names
}

// The planner's recommended preparation for the orientation, with the user's overrides.
path::MeshSurfaceOptions mesh_options(const PlanArgs& args) {
  path::MeshSurfaceOptions options = path::mesh_surface_options_for(parse_orientation(args.orientation));
  options.normals.radius = args.normal_radius;
  options.normals.min_radius = args.tool_radius;
  if (args.smooth_radius) options.normals.smooth_radius = *args.smooth_radius;
  options.estimate_normals = options.estimate_normals || options.normals.smooth_radius != 0.0;
  return options;
}

LoadedSurface load_surface(const PlanArgs& args, path::PlanMode mode, const surface::MeshOptions& mesher,
                           std::vector<std::string>& warnings) {
  io::LoadOptions load;
  if (!args.transform.empty()) load.X_VS = parse_transform_option(args.transform);
  surface::PlaneFitOptions fit_options;
  fit_options.flat_rms = args.flat_rms;
  LoadedSurface out;
  const bool wants_plane = mode != path::PlanMode::kTransect;
  if (io::is_mesh_file(args.surface_path)) {
    io::MeshLoad loaded = io::read_mesh(args.surface_path, load);
    for (const auto& w : loaded.warnings) warnings.push_back(w);
    // The flat verdict of a mesh comes from a plane fitted to its vertices.
    if (wants_plane && mode != path::PlanMode::kTemplate) {
      out.plane_fit = surface::fit_plane(cloud_of(loaded.mesh.vertices), fit_options);
    }
    out.mesh = path::make_mesh_surface(std::move(loaded.mesh), mesh_options(args));
  } else {
    const io::CloudLoad loaded = io::read_cloud(args.surface_path, load);
    for (const auto& w : loaded.warnings) warnings.push_back(w);
    if (wants_plane) out.plane_fit = surface::fit_plane(loaded.cloud, fit_options);
    const bool wants_mesh = mode == path::PlanMode::kTransect ||
                            mode == path::PlanMode::kTemplate ||
                            (mode == path::PlanMode::kAuto && !out.plane_fit->flat);
    if (wants_mesh) {
      surface::MeshResult meshed = mesh_cloud(loaded.cloud, mesher, args.surface_path);
      out.mesh = path::make_mesh_surface(std::move(meshed.mesh), mesh_options(args));
    }
  }
  if (out.mesh && out.mesh->faces_dropped > 0) {
    warnings.push_back(args.surface_path + ": " + std::to_string(out.mesh->faces_dropped) +
                       " degenerate faces dropped");
  }
  return out;
}


int run_plan(const PlanArgs& args) {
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

  path::PlanRequest request;
  request.mode = mode;
  request.step = args.step;
  request.orientation = parse_orientation(args.orientation);
  request.standoff = args.standoff;
  request.bridge_gaps = args.bridge_gaps;
  request.skip_off_surface = args.skip_off_surface;
  request.template_length = args.template_length;
  request.flat_rms = args.flat_rms;
  // Cheap checks first: the targets and the template, before the surface is read and meshed.
  if (!args.template_expression.empty()) {
    path::validate_template_expression(args.template_expression);
    request.template_curve = path::TemplateCurve::from_expression(args.template_expression);
  } else if (!args.template_points.empty()) {
    request.template_curve = path::read_template_points(args.template_points);
  }
  request.indications = path::read_targets_json(args.targets_path);

  std::vector<std::string> warnings;
  LoadedSurface surface = load_surface(args, mode, mesher, warnings);
  request.plane_fit = surface.plane_fit;
  request.mesh = surface.mesh;
  path::PlanResult result = path::plan(request);
  for (const auto& w : result.warnings) warnings.push_back(w);

  std::vector<std::pair<std::string, std::string>> outputs;
  outputs.emplace_back(args.output_path,
                       plan_json(request, result, args.surface_path, warnings));
  if (!args.csv_path.empty()) outputs.emplace_back(args.csv_path, path::trajectory_to_csv(result.trajectory));
  if (!args.svg_path.empty()) {
    const std::string title = "aimpath plan: " + path::to_string(result.mode) + " on " +
                              std::filesystem::path(args.surface_path).filename().string() + ", " +
                              std::to_string(result.trajectory.points.size()) + " points";
    outputs.emplace_back(args.svg_path, plan_svg(request, result, title));
  }
  write_all(outputs);

  for (const auto& w : warnings) warn(w);
  std::cerr << "mode: " << path::to_string(result.mode) << " (" << result.reason << ")\n"
            << quality_summary(result) << '\n';
  if (result.quality.has_accuracy) std::cerr << accuracy_summary(request, result) << '\n';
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
  app->add_option("--transform", args->transform,
                  "Frame of the surface file: ned | frd | identity | 16 numbers (row-major 4x4 X_VS)");
  app->add_option("-o,--output", args->output_path, "TRAJ.json to write")->required();
  app->add_option("--csv", args->csv_path, "Also write the points as CSV (MATLAB/Simulink)");
  app->add_option("--svg", args->svg_path, "Also write a picture (top view and section profile)");
  return Command{app, [args]() -> int { return run_plan(*args); }};
}

}  // namespace aimpath::cli
