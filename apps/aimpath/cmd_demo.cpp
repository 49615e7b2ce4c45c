// aimpath demo: the built-in scene (seabed, rough patch, pipe) scanned by a multibeam
// sonar and by a dense mosaic, the seabed plane fitted, both scans meshed, and the meshes
// compared with the analytic ground truth; then an operator aims the pan/tilt camera at
// targets and the three trajectory modes (flat, transect, template) are planned, written
// and checked against the exact geometry; last, each path is smoothed, timed and solved
// for the paper's arm (§6), and validated. Writes its files into --out.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/motion_plan.hpp"
#include "aimpath/arm/reach.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "aimpath/path/planner.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "aimpath/scene/sampling.hpp"
#include "aimpath/scene/scene.hpp"
#include "aimpath/surface/mesher.hpp"
#include "aimpath/surface/plane_fit.hpp"
#include "cli_common.hpp"
#include "plan_output.hpp"

namespace aimpath::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out_dir = "aimpath-demo";
  std::uint64_t seed = 1;
};

struct Accuracy {
  double vertex_rms = 0.0, vertex_max = 0.0;
  double centroid_rms = 0.0, centroid_max = 0.0;
};

// Distances to the analytic surface of the vertices (measurement noise that survived)
// and of the face centroids (plus the error of interpolating between measurements).
Accuracy accuracy(const scene::Scene& truth, const TriangleMesh& mesh) {
  Accuracy a;
  for (const Vec3& v : mesh.vertices) {
    const double d = scene::distance_to_surface(truth, v);
    a.vertex_rms += d * d;
    a.vertex_max = std::max(a.vertex_max, d);
  }
  for (const Face& f : mesh.faces) {
    const Vec3 c = (mesh.vertices[f[0]] + mesh.vertices[f[1]] + mesh.vertices[f[2]]) / 3.0;
    const double d = scene::distance_to_surface(truth, c);
    a.centroid_rms += d * d;
    a.centroid_max = std::max(a.centroid_max, d);
  }
  if (!mesh.vertices.empty()) a.vertex_rms = std::sqrt(a.vertex_rms / static_cast<double>(mesh.vertices.size()));
  if (!mesh.faces.empty()) a.centroid_rms = std::sqrt(a.centroid_rms / static_cast<double>(mesh.faces.size()));
  return a;
}

nlohmann::json mesh_json(const std::string& file, const surface::MeshResult& r, const Accuracy& a) {
  const surface::MeshStats& s = r.stats;
  return {{"file", file},
          {"method", std::string(surface::to_string(s.method))},
          {"vertices", r.mesh.num_vertices()},
          {"triangles", s.triangles},
          {"boundary_loops", s.boundary_loops},
          {"points_in", s.points_in},
          {"points_used", s.points_used},
          {"points_dropped", s.points_dropped},
          {"points_invalid", s.points_invalid},
          {"points_outliers", s.points_outliers},
          {"dropped_degenerate", s.dropped_degenerate},
          {"dropped_long_edges", s.dropped_long_edges},
          {"max_edge", s.max_edge},
          {"accuracy",
           {{"vertex_rms", a.vertex_rms},
            {"vertex_max", a.vertex_max},
            {"face_centroid_rms", a.centroid_rms},
            {"face_centroid_max", a.centroid_max}}}};
}

std::string mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", metres * 1e3);
  return buf;
}

std::string fixed(double v, int digits = 3) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// The operator's pan/tilt camera, under the vehicle's bow (vehicle frame, metres).
const Vec3 kCamera_V(0.30, 0.0, -0.30);
// The operator aims to this resolution (the platform's step), degrees.
constexpr double kAimResolutionDeg = 0.05;

double round_to(double value, double step) { return std::round(value / step) * step; }

// One operation of the demo: what the operator wants done, where.
struct Operation {
  std::string name;            // file stem: targets_<name>.json, traj_<name>.json, …
  path::PlanMode mode;
  std::string what;            // for the summary
  std::vector<Eigen::Vector2d> aim_xy;  // (x, y) of the points the operator aims at
  std::string template_expression;      // template mode only
};

// The three modes of the paper on the built-in scene: a straight pass on the bottom in
// front of the pipe (§3), a transect across the pipe (§4), a cleaning pattern along the
// top of the pipe (§5).
std::vector<Operation> demo_operations() {
  return {
      {"flat", path::PlanMode::kFlat, "straight passes on the bottom before the pipe (plane, §3)",
       {{0.45, 0.40}, {0.45, -0.30}, {0.70, -0.30}}, ""},
      {"transect", path::PlanMode::kTransect, "a transect over the pipe, its hidden flanks bridged (mesh, §4)",
       {{0.55, 0.25}, {1.45, 0.25}, {1.45, 0.60}}, ""},
      {"template", path::PlanMode::kTemplate, "a cleaning pattern along the top of the pipe (template, §5)",
       {{1.0, -0.35}, {1.0, 0.35}}, "0.06*sin(45*x)"},
  };
}

// The camera's pan/tilt for a point, rounded as the operator's platform would be
// (inverse of path::pan_tilt_direction: direction = (cos t cos p, cos t sin p, −sin t)).
std::array<double, 2> aim_deg(const Vec3& p_V) {
  const Vec3 d = p_V - kCamera_V;
  const double pan = std::atan2(d.y(), d.x()) * 180.0 / M_PI;
  const double tilt = std::atan2(-d.z(), std::hypot(d.x(), d.y())) * 180.0 / M_PI;
  return {round_to(pan, kAimResolutionDeg), round_to(tilt, kAimResolutionDeg)};
}

// How the planned path compares with the exact scene (not with the model it was planned
// on, which the planner's quality report does).
struct TruthCheck {
  std::vector<double> target_error;  // |A_i − the point aimed at|, metres
  double distance_rms = 0.0, distance_max = 0.0;  // path to the true surface
  double angle_mean_deg = 0.0, angle_max_deg = 0.0;  // a against the true inward normal
};

TruthCheck check_against_truth(const scene::Scene& truth, const path::Trajectory& trajectory,
                               const std::vector<Vec3>& aimed_V) {
  TruthCheck c;
  for (std::size_t i = 0; i < aimed_V.size() && i < trajectory.targets.size(); ++i)
    c.target_error.push_back((trajectory.targets[i] - aimed_V[i]).norm());
  for (const path::TrajectoryPoint& q : trajectory.points) {
    const double d = scene::distance_to_surface(truth, q.p);
    c.distance_rms += d * d;
    c.distance_max = std::max(c.distance_max, d);
    const Vec3 inward = -scene::surface_normal(truth, q.p.x(), q.p.y());
    const double angle = std::acos(std::clamp(q.a.dot(inward), -1.0, 1.0)) * 180.0 / M_PI;
    c.angle_mean_deg += angle;
    c.angle_max_deg = std::max(c.angle_max_deg, angle);
  }
  if (const auto n = static_cast<double>(trajectory.points.size()); n > 0) {
    c.distance_rms = std::sqrt(c.distance_rms / n);
    c.angle_mean_deg /= n;
  }
  return c;
}

// The tool's speed along the path in the demo, m/s (a cleaning brush's pace).
constexpr double kToolSpeed = 0.05;

// §6 for one planned trajectory on the paper's arm at its default mount: reach of every
// point, then smoothing, timing, IK and validation (slowing down where the limits ask).
// Writes timed_<op>.json and, when the arm can do it, joints_<op>.json; returns the
// summary's "motion" entry.
nlohmann::json carry_to_the_arm(const fs::path& dir, const std::string& stem, const path::Trajectory& trajectory) {
  const arm::ArmModel& model = arm::paper_arm();
  arm::MotionRequest request;
  request.timing.speed = kToolSpeed;
  const arm::ReachReport reach = arm::check_reach(model, request.X_VB, trajectory);
  const arm::MotionPlan motion = arm::plan_motion(trajectory, model, request);
  std::vector<std::pair<std::string, std::string>> outputs = {
      {(dir / ("timed_" + stem + ".json")).string(), motion::timed_to_json(motion.timed)}};
  if (motion.ok())
    outputs.emplace_back((dir / ("joints_" + stem + ".json")).string(),
                         arm::joints_to_json(model, request.X_VB, motion.joints, motion.slow_down_factor,
                                             motion.timed.timing.speed));
  write_all(outputs);
  nlohmann::json files = nlohmann::json::array();
  for (const auto& [file, text] : outputs) files.push_back(fs::path(file).filename().string());
  return {{"arm", "paper_5dof"},
          {"reachable_points", reach.reachable},
          {"points", reach.points.size()},
          {"max_miss", reach.max_miss},
          {"valid", motion.ok()},
          {"problem", motion.ok() ? std::string() : motion.issue->message()},
          {"speed", motion.timed.timing.speed},
          {"slow_down_factor", motion.slow_down_factor},
          {"duration", motion.timed.duration()},
          {"samples", motion.timed.samples.size()},
          {"files", files}};
}

// Plans every demo operation on the fitted plane / the mosaic's mesh, writes targets,
// trajectory (JSON, CSV) and picture per operation, and returns the summary's "plans".
nlohmann::json plan_operations(const fs::path& dir, const scene::Scene& truth,
                               const surface::PlaneFit& plane, const surface::PlaneFitOptions& plane_options,
                               const std::shared_ptr<const path::MeshSurface>& mesh,
                               const std::string& mesh_file) {
  nlohmann::json plans = nlohmann::json::array();
  for (const Operation& op : demo_operations()) {
    std::vector<Vec3> aimed_V;
    nlohmann::json pan_tilt = nlohmann::json::array();
    path::PlanRequest request;
    for (const Eigen::Vector2d& xy : op.aim_xy) {
      aimed_V.emplace_back(xy.x(), xy.y(), scene::surface_height(truth, xy.x(), xy.y()));
      const auto [pan, tilt] = aim_deg(aimed_V.back());
      pan_tilt.push_back({pan, tilt});
      request.indications.push_back(path::indication_from_pan_tilt_deg(kCamera_V, pan, tilt));
    }
    request.mode = op.mode;
    request.plane_fit = plane;
    request.flat_rms = plane_options.flat_rms;
    request.flat_inlier_fraction = plane_options.flat_inlier_fraction;
    request.mesh = mesh;
    request.step = op.mode == path::PlanMode::kFlat ? 0.02 : 0.0;
    // Seen from above, the pipe's flanks below its equator are hidden: the mosaic has no
    // points there and the mesh a gap at each flank, which the tool crosses straight.
    request.bridge_gaps = op.mode == path::PlanMode::kTransect;
    if (!op.template_expression.empty())
      request.template_curve = path::TemplateCurve::from_expression(op.template_expression);
    const path::PlanResult result = path::plan(request);
    const TruthCheck check = check_against_truth(truth, result.trajectory, aimed_V);

    const std::string stem = op.name;
    const nlohmann::json targets = {
        {"format", "aimpath.targets/1"},
        {"frame", "vehicle"},
        {"camera", {{"position", to_json(kCamera_V)}, {"pan_tilt_deg", pan_tilt}}}};
    const std::string title = "aimpath demo: " + op.what + ", " +
                              std::to_string(result.trajectory.points.size()) + " points";
    write_all({{(dir / ("targets_" + stem + ".json")).string(), targets.dump(2) + "\n"},
               {(dir / ("traj_" + stem + ".json")).string(),
                plan_json(request, result, mesh_file, result.warnings)},
               {(dir / ("traj_" + stem + ".csv")).string(), path::trajectory_to_csv(result.trajectory)},
               {(dir / ("traj_" + stem + ".svg")).string(), plan_svg(request, result, title)}});

    nlohmann::json arm_motion = carry_to_the_arm(dir, stem, result.trajectory);
    plans.push_back({{"name", stem},
                     {"motion", arm_motion},
                     {"mode", path::to_string(result.mode)},
                     {"what", op.what},
                     {"surface", result.on_mesh ? mesh_file : std::string("fitted plane")},
                     {"files", {"targets_" + stem + ".json", "traj_" + stem + ".json",
                                "traj_" + stem + ".csv", "traj_" + stem + ".svg"}},
                     {"points", result.trajectory.points.size()},
                     {"length", result.trajectory.points.empty() ? 0.0 : result.trajectory.points.back().s},
                     {"quality", {{"max_distance", result.quality.max_distance},
                                  {"mean_distance", result.quality.mean_distance},
                                  {"max_angle_deg", result.quality.max_angle_deg},
                                  {"mean_angle_deg", result.quality.mean_angle_deg}}},
                     {"against_truth", {{"target_error", check.target_error},
                                        {"distance_rms", check.distance_rms},
                                        {"distance_max", check.distance_max},
                                        {"angle_mean_deg", check.angle_mean_deg},
                                        {"angle_max_deg", check.angle_max_deg}}}});
  }
  return plans;
}

// What auto would choose for the transect's targets, and why.
std::pair<std::string, std::string> auto_choice(const surface::PlaneFit& plane,
                                                const surface::PlaneFitOptions& plane_options,
                                                const std::shared_ptr<const path::MeshSurface>& mesh,
                                                const scene::Scene& truth) {
  path::PlanRequest request;
  request.mode = path::PlanMode::kAuto;
  request.bridge_gaps = true;
  request.plane_fit = plane;
  request.flat_rms = plane_options.flat_rms;
  request.flat_inlier_fraction = plane_options.flat_inlier_fraction;
  request.mesh = mesh;
  const Operation transect = demo_operations()[1];
  for (const Eigen::Vector2d& xy : transect.aim_xy) {
    const auto [pan, tilt] = aim_deg(Vec3(xy.x(), xy.y(), scene::surface_height(truth, xy.x(), xy.y())));
    request.indications.push_back(path::indication_from_pan_tilt_deg(kCamera_V, pan, tilt));
  }
  const path::PlanResult result = path::plan(request);
  return {path::to_string(result.mode), result.reason};
}

int run_demo(const DemoArgs& args) {
  const fs::path dir(args.out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw IoError(args.out_dir + ": cannot create the output directory" +
                  (ec ? ": " + ec.message() : std::string()));

  const scene::Scene truth = scene::default_scene(args.seed);
  scene::SonarSpec sonar;
  sonar.seed = args.seed;
  // A short range so that the far corners of the fan get no echo: the organized cloud then
  // carries NaN grid places, as real multibeam data does.
  sonar.max_range = 2.2;
  const scene::LabelledCloud multibeam = scene::scan_multibeam_labelled(truth, sonar);
  scene::GridSampling mosaic;
  mosaic.seed = args.seed + 1;  // a stream apart from the sonar's
  mosaic.outlier_fraction = 0.005;
  mosaic.hole = scene::Disc{Eigen::Vector2d(0.55, -0.55), 0.12};
  const scene::LabelledCloud grid = scene::sample_unorganized_labelled(truth, mosaic);

  io::write_ply(dir / "scan_organized.ply", multibeam.cloud);
  io::write_ply(dir / "scan.ply", grid.cloud);

  surface::PlaneFitOptions plane_options;
  plane_options.seed = args.seed;
  const surface::PlaneFit plane = surface::fit_plane(grid.cloud, plane_options);

  surface::MeshOptions organized;
  organized.method = surface::MeshMethod::kOrganized;
  organized.p_VS = sonar.X_VS.translation();
  const surface::MeshResult mesh_organized = surface::build_mesh(multibeam.cloud, organized);
  surface::MeshOptions delaunay;
  delaunay.method = surface::MeshMethod::kDelaunay;
  delaunay.outlier_k = 8;  // the mosaic's spikes: 0.1–0.5 m off a 3 cm grid
  delaunay.outlier_std_ratio = 2.0;
  const surface::MeshResult mesh_unorganized = surface::build_mesh(grid.cloud, delaunay);
  io::write_ply(dir / "mesh_organized.ply", mesh_organized.mesh);
  io::write_ply(dir / "mesh.ply", mesh_unorganized.mesh);

  const Accuracy acc_organized = accuracy(truth, mesh_organized.mesh);
  const Accuracy acc_unorganized = accuracy(truth, mesh_unorganized.mesh);

  std::size_t returns = 0;
  for (const scene::SurfacePart p : multibeam.part) returns += p != scene::SurfacePart::kNone;
  const scene::Pipe& pipe = *truth.pipe;
  const std::string not_flat_reason =
      plane.flat ? std::string()
                 : "rms " + mm(plane.rms) + " (limit " + mm(plane_options.flat_rms) + "), " +
                       fixed(100.0 * plane.inlier_fraction(), 1) + " % inliers (need " +
                       fixed(100.0 * plane_options.flat_inlier_fraction, 0) + " %)";

  nlohmann::json summary = {
      {"format", "aimpath.demo/1"},
      {"frame", "vehicle"},
      {"seed", args.seed},
      {"scene",
       {{"bottom_z0", truth.z0},
        {"bottom_slope", {truth.slope.x(), truth.slope.y()}},
        {"rough_patch", {{"centre", {truth.rough->centre.x(), truth.rough->centre.y()}},
                         {"radius", truth.rough->radius}}},
        {"pipe", {{"axis_point", to_json(pipe.p_V_axis)},
                  {"axis_direction", to_json(pipe.axis_direction())},
                  {"radius", pipe.radius}}}}},
      {"scans",
       {{"organized", {{"file", "scan_organized.ply"},
                       {"width", multibeam.cloud.width},
                       {"height", multibeam.cloud.height},
                       {"returns", returns},
                       {"no_return", multibeam.cloud.size() - returns},
                       {"range_noise", sonar.range_noise},
                       {"sonar_origin", to_json(sonar.X_VS.translation())}}},
        {"unorganized", {{"file", "scan.ply"},
                         {"points", grid.cloud.size()},
                         {"spacing", mosaic.spacing},
                         {"noise", mosaic.noise},
                         {"outlier_fraction", mosaic.outlier_fraction}}}}},
      {"plane",
       {{"source", "scan.ply"},
        {"normal", to_json(plane.plane.m)},
        {"d", plane.plane.d},
        {"rms", plane.rms},
        {"inliers", plane.inliers},
        {"points", plane.points},
        {"inlier_threshold", plane.inlier_threshold},
        {"flat", plane.flat},
        {"why_not_flat", not_flat_reason}}},
      {"meshes",
       {{"organized", mesh_json("mesh_organized.ply", mesh_organized, acc_organized)},
        {"unorganized", mesh_json("mesh.ply", mesh_unorganized, acc_unorganized)}}}};
  // The operator's part: aim, plan, check. The plane path uses the fit above; the mesh
  // paths use the mosaic's mesh (the denser, wider of the two scans) as written to
  // mesh.ply, so that `aimpath plan` on the demo's files gives the same trajectories.
  const auto mesh_surface = path::make_mesh_surface(
      io::read_mesh(dir / "mesh.ply").mesh, path::mesh_surface_options_for(path::PlanRequest{}.orientation));
  summary["plans"] = plan_operations(dir, truth, plane, plane_options, mesh_surface, "mesh.ply");
  const auto [auto_mode, auto_reason] = auto_choice(plane, plane_options, mesh_surface, truth);
  summary["auto"] = {{"mode", auto_mode}, {"reason", auto_reason}};
  summary["camera"] = {{"position", to_json(kCamera_V)}, {"aim_resolution_deg", kAimResolutionDeg}};
  write_json_file((dir / "summary.json").string(), summary);

  std::cout << "aimpath demo (seed " << args.seed << ") -> " << dir.string() << "/\n"
            << "  scene: bottom " << fixed(-truth.z0, 1)
            << " m below the vehicle, a rough patch, a pipe of radius " << fixed(pipe.radius, 2)
            << " m along y at x = " << fixed(pipe.p_V_axis.x(), 2) << " m\n"
            << "  scan_organized.ply: multibeam " << multibeam.cloud.width << " x "
            << multibeam.cloud.height << ", " << returns << " returns, "
            << multibeam.cloud.size() - returns << " without an echo (beyond " << fixed(sonar.max_range, 1)
            << " m); the pipe hides the bottom behind it\n"
            << "  scan.ply: mosaic of " << grid.cloud.size() << " points, 0.5 % outliers, a hole\n"
            << "  plane: m = (" << fixed(plane.plane.m.x()) << ", " << fixed(plane.plane.m.y())
            << ", " << fixed(plane.plane.m.z()) << "), d = " << fixed(plane.plane.d) << " m: "
            << (plane.flat ? "flat enough for a plane path"
                           : "NOT flat enough for a plane path (" + not_flat_reason +
                                 "): the pipe and the rough patch stand out; use the mesh")
            << '\n';
  for (const auto& [name, result, acc] :
       {std::tuple{"mesh_organized.ply", &mesh_organized, acc_organized},
        std::tuple{"mesh.ply", &mesh_unorganized, acc_unorganized}}) {
    std::cout << "  " << name << ": " << result->stats.triangles << " triangles, "
              << result->stats.boundary_loops << " boundary loops; vertices " << mm(acc.vertex_rms)
              << " RMS from the true surface (max " << mm(acc.vertex_max) << "), face centres "
              << mm(acc.centroid_rms) << " RMS\n";
  }
  std::cout << "  camera at (" << fixed(kCamera_V.x(), 2) << ", " << fixed(kCamera_V.y(), 2) << ", "
            << fixed(kCamera_V.z(), 2) << ") m, aimed in steps of " << kAimResolutionDeg << " deg\n";
  for (const nlohmann::json& plan : summary["plans"]) {
    const nlohmann::json& truth_check = plan["against_truth"];
    double target_max = 0.0;
    for (const double e : truth_check["target_error"]) target_max = std::max(target_max, e);
    std::cout << "  traj_" << plan["name"].get<std::string>() << ".{json,csv,svg}: "
              << plan["what"].get<std::string>() << "; " << plan["points"].get<std::size_t>()
              << " points, " << fixed(plan["length"].get<double>(), 2) << " m; targets within "
              << mm(target_max) << " of the aim; against the true surface: " << mm(truth_check["distance_rms"])
              << " RMS (max " << mm(truth_check["distance_max"]) << "), approach "
              << fixed(truth_check["angle_mean_deg"], 1) << " deg mean (max "
              << fixed(truth_check["angle_max_deg"], 1) << " deg) off the normal\n";
  }
  for (const nlohmann::json& plan : summary["plans"]) {
    const nlohmann::json& m = plan["motion"];
    std::cout << "  arm, " << plan["name"].get<std::string>() << ": " << m["reachable_points"].get<std::size_t>()
              << " of " << m["points"].get<std::size_t>() << " points in reach";
    if (m["reachable_points"] != m["points"]) std::cout << " (misses by up to " << mm(m["max_miss"]) << ")";
    if (m["valid"].get<bool>()) {
      std::cout << "; valid: " << m["samples"].get<std::size_t>() << " samples, "
                << fixed(m["duration"].get<double>(), 1) << " s at " << fixed(m["speed"].get<double>() * 1e3, 1)
                << " mm/s";
      if (m["slow_down_factor"].get<double>() < 1.0)
        std::cout << " (slowed to " << fixed(100.0 * m["slow_down_factor"].get<double>(), 0)
                  << " % for the joint limits)";
      std::cout << " -> joints_" << plan["name"].get<std::string>() << ".json\n";
    } else {
      std::cout << "; NOT valid, nothing for the controller: " << m["problem"].get<std::string>() << "\n";
    }
  }
  std::cout << "  auto would choose " << auto_mode << " (" << auto_reason << ")\n";
  std::cout << "  summary.json\n" << std::flush;
  return kExitOk;
}

}  // namespace

Command make_demo_command(CLI::App& parent) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* app = parent.add_subcommand(
      "demo", "Scan the built-in seabed scene (with a pipe), fit the plane, mesh both scans, aim "
              "the camera at targets, plan the flat, transect and template paths, compare "
              "everything with the ground truth, and carry each path to the paper's 5-DOF arm "
              "(smooth, time, IK, validate)");
  app->add_option("--out", args->out_dir, "Output directory (created if missing)")->capture_default_str();
  app->add_option("--seed", args->seed, "Seed of the scene's rough patch and of the scans' noise")
      ->capture_default_str();
  return Command{app, [args]() -> int { return run_demo(*args); }};
}

}  // namespace aimpath::cli
