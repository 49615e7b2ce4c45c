// The built-in scenario (demo.hpp). The three plans and their motion go through one
// Operation on the surface the demo built, exactly as a front end would drive it.
#include "aimpath/operation/demo.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <tuple>

#include <nlohmann/json.hpp>

#include "aimpath/cloud/dvl_beams.hpp"
#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/operation/documents.hpp"
#include "aimpath/operation/operation.hpp"
#include "aimpath/operation/truth.hpp"
#include "aimpath/path/targets.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "aimpath/scene/sampling.hpp"
#include "aimpath/scene/scene.hpp"
#include "aimpath/surface/dvl_plane.hpp"
#include "aimpath/surface/mesher.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace aimpath::operation {
namespace {

namespace fs = std::filesystem;

nlohmann::json to_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

// Writes every (file, text) or none.
void write_all(const std::vector<std::pair<std::string, std::string>>& outputs) {
  std::vector<AtomicOutput> files;
  for (const auto& [file, text] : outputs) files.push_back({file, [&text = text](std::ostream& out) { out << text; }});
  write_files_atomic(files);
}

nlohmann::json mesh_json(const std::string& file, const surface::MeshResult& r, const MeshAccuracy& a) {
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
          {"spacing_factor", s.spacing_factor},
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
struct Task {
  std::string name;            // file stem: targets_<name>.json, traj_<name>.json, …
  path::PlanMode mode;
  std::string what;            // for the summary
  std::vector<Eigen::Vector2d> aim_xy;  // (x, y) of the points the operator aims at
  std::string template_expression;      // template mode only
};

// The three modes of the paper on the built-in scene: a straight pass on the bottom in
// front of the pipe (§3), a transect across the pipe (§4), a cleaning pattern along the
// top of the pipe (§5).
std::vector<Task> demo_tasks() {
  return {
      {"flat", path::PlanMode::kFlat, "straight passes on the bottom before the pipe (plane, §3)",
       {{0.45, 0.40}, {0.45, -0.30}, {0.70, -0.30}}, ""},
      {"transect", path::PlanMode::kTransect, "a transect over the pipe, its hidden flanks bridged (mesh, §4)",
       {{0.55, 0.25}, {1.45, 0.25}, {1.45, 0.60}}, ""},
      {"template", path::PlanMode::kTemplate, "a cleaning pattern along the top of the pipe (template, §5)",
       {{1.0, -0.35}, {1.0, 0.35}}, "0.06*sin(45*x)"},
  };
}

// The camera's pan/tilt for a point, rounded as the operator's platform would be.
std::array<double, 2> aim_deg(const Vec3& p_V) {
  const auto [pan, tilt] = path::pan_tilt_deg_towards(kCamera_V, p_V);
  return {round_to(pan, kAimResolutionDeg), round_to(tilt, kAimResolutionDeg)};
}

// The DVL under the hull (Table 1: 0.9 m high, so its transducers 0.45 m below the centre
// of buoyancy): four beams 30 deg off the vertical in a Janus cross, ranged on the exact
// scene. These are the few bottom points of §3 (Fig. 3) that the plane can come from.
const Vec3 kDvl_V(0.0, 0.0, -0.45);
constexpr double kDvlBeamAngleDeg = 30.0;

std::vector<cloud::DvlBeam> dvl_beams(const scene::Scene& truth) {
  std::vector<cloud::DvlBeam> beams;
  const double off = kDvlBeamAngleDeg * M_PI / 180.0;
  for (int k = 0; k < 4; ++k) {
    const double azimuth = (45.0 + 90.0 * k) * M_PI / 180.0;
    const Vec3 direction(std::sin(off) * std::cos(azimuth), std::sin(off) * std::sin(azimuth), -std::cos(off));
    const auto hit = scene::intersect(truth, kDvl_V, direction, 20.0);
    if (!hit) throw ProcessingError("demo: DVL beam " + std::to_string(k) + " finds no bottom within 20 m");
    beams.push_back({kDvl_V, direction, hit->t});
  }
  return beams;
}

std::string dvl_json(const std::vector<cloud::DvlBeam>& beams) {
  nlohmann::json list = nlohmann::json::array();
  for (const cloud::DvlBeam& b : beams)
    list.push_back({{"origin", to_json(b.origin_V)}, {"direction", to_json(b.direction_V)}, {"range", b.range}});
  const nlohmann::json doc = {{"format", "aimpath.dvl/1"}, {"frame", "vehicle"}, {"beams", list}};
  return doc.dump(2) + "\n";
}

// The tool's speed along the path in the demo, m/s (a cleaning brush's pace).
constexpr double kToolSpeed = 0.05;

// A failed step ends the demo with the stage's own error, as if it had thrown.
void require(const Result& result) {
  if (result.ok()) return;
  if (result.status == Status::kInvalidInput) throw InputError(result.message);
  if (result.status == Status::kIoError) throw IoError(result.message);
  throw ProcessingError(result.message);
}

// §6 for the operation's plan on the paper's arm at its default mount: reach of every
// point, then smoothing, timing, IK, validation (slowing down where the limits ask) and the
// collision check against the hull of Table 1 and the scan's mesh.
// Writes timed_<op>.json and, when the arm can do it, joints_<op>.json; returns the
// summary's "motion" entry.
nlohmann::json carry_to_the_arm(Operation& op, const fs::path& dir, const std::string& stem) {
  MotionOptions motion;
  motion.timing.speed = kToolSpeed;
  op.set_motion_options(motion);
  ArmSetup arm;
  arm.slow_down = true;
  op.set_arm(arm);
  require(op.reach());
  const Result solved = op.smooth_and_solve();
  const std::shared_ptr<const Joints> joints = op.joints();
  if (!solved.ok() && !(joints && joints->issue)) require(solved);  // not a validation verdict
  const arm::ReachReport& reach = op.reach_result()->report;
  std::vector<std::pair<std::string, std::string>> outputs = {
      {(dir / ("timed_" + stem + ".json")).string(), timed_json(joints->timed)}};
  if (joints->valid()) outputs.emplace_back((dir / ("joints_" + stem + ".json")).string(), joints_json(*joints));
  write_all(outputs);
  nlohmann::json files = nlohmann::json::array();
  for (const auto& [file, text] : outputs) files.push_back(fs::path(file).filename().string());
  return {{"arm", "paper_5dof"},
          {"reachable_points", reach.reachable},
          {"points", reach.points.size()},
          {"max_miss", reach.max_miss},
          {"valid", joints->valid()},
          {"problem", joints->valid() ? std::string() : joints->issue->message()},
          {"speed", joints->timed.timing.speed},
          {"slow_down_factor", joints->slow_down_factor},
          {"duration", joints->timed.duration()},
          {"samples", joints->timed.samples.size()},
          {"min_clearance", joints->collision && joints->collision->closest
                                ? nlohmann::json(joints->collision->closest->clearance.distance)
                                : nlohmann::json(nullptr)},
          {"files", files}};
}

// The indications of a task's aim points, aimed as the operator's platform allows.
struct Aim {
  std::vector<Vec3> aimed_V;                // the points aimed at, on the true surface
  std::vector<path::Indication> indications;
  nlohmann::json pan_tilt = nlohmann::json::array();
};

Aim aim(const scene::Scene& truth, const Task& task) {
  Aim a;
  for (const Eigen::Vector2d& xy : task.aim_xy) {
    a.aimed_V.emplace_back(xy.x(), xy.y(), scene::surface_height(truth, xy.x(), xy.y()));
    const auto [pan, tilt] = aim_deg(a.aimed_V.back());
    a.pan_tilt.push_back({pan, tilt});
    a.indications.push_back(path::indication_from_pan_tilt_deg(kCamera_V, pan, tilt));
  }
  return a;
}

// Plans every demo task on the fitted plane / the mosaic's mesh (the operation's
// surface), writes targets, trajectory (JSON, CSV) and picture per task, and returns the
// summary's "plans".
nlohmann::json plan_operations(Operation& op, const fs::path& dir, const scene::Scene& truth) {
  nlohmann::json plans = nlohmann::json::array();
  for (const Task& task : demo_tasks()) {
    const Aim a = aim(truth, task);
    op.set_indications(a.indications);
    PlanOptions options;
    options.mode = task.mode;
    options.step = task.mode == path::PlanMode::kFlat ? 0.02 : 0.0;
    // Seen from above, the pipe's flanks below its equator are hidden: the mosaic has no
    // points there and the mesh a gap at each flank, which the tool crosses straight.
    options.bridge_gaps = task.mode == path::PlanMode::kTransect;
    if (!task.template_expression.empty())
      options.template_curve = path::TemplateCurve::from_expression(task.template_expression);
    op.set_plan_options(options);
    require(op.plan());
    const std::shared_ptr<const Plan> plan = op.plan_result();
    const path::PlanResult& result = *plan->result;
    const PathAccuracy check = path_accuracy(truth, result.trajectory, a.aimed_V);

    const std::string stem = task.name;
    const nlohmann::json targets = {
        {"format", "aimpath.targets/1"},
        {"frame", "vehicle"},
        {"camera", {{"position", to_json(kCamera_V)}, {"pan_tilt_deg", a.pan_tilt}}}};
    const std::string title = "aimpath demo: " + task.what + ", " +
                              std::to_string(result.trajectory.points.size()) + " points";
    write_all({{(dir / ("targets_" + stem + ".json")).string(), targets.dump(2) + "\n"},
               {(dir / ("traj_" + stem + ".json")).string(), trajectory_json(*plan)},
               {(dir / ("traj_" + stem + ".csv")).string(), trajectory_csv(*plan)}});

    nlohmann::json arm_motion = carry_to_the_arm(op, dir, stem);
    // The picture after the reach check, so that it shows which points the arm reaches.
    write_all({{(dir / ("traj_" + stem + ".svg")).string(), trajectory_svg(*plan, title, op.reach_result().get())}});
    plans.push_back({{"name", stem},
                     {"motion", arm_motion},
                     {"mode", path::to_string(result.mode)},
                     {"what", task.what},
                     {"surface", result.on_mesh ? op.surface()->source : std::string("fitted plane")},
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
std::pair<std::string, std::string> auto_choice(Operation& op, const scene::Scene& truth) {
  op.set_indications(aim(truth, demo_tasks()[1]).indications);
  PlanOptions options;
  options.mode = path::PlanMode::kAuto;
  options.bridge_gaps = true;
  op.set_plan_options(options);
  require(op.plan());
  const path::PlanResult& result = *op.plan_result()->result;
  return {path::to_string(result.mode), result.reason};
}

}  // namespace

std::string run_demo(const DemoOptions& args) {
  const fs::path dir(args.out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw IoError(args.out_dir.string() + ": cannot create the output directory" +
                  (ec ? ": " + ec.message() : std::string()));

  auto progress = [&](const char* phase, double fraction) {
    if (args.progress) args.progress(Progress{"demo", phase, fraction, true});
  };
  progress("scanning the scene", 0.0);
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

  progress("fitting the plane", 0.1);
  surface::PlaneFitOptions plane_options;
  plane_options.seed = args.seed;
  const surface::PlaneFit plane = surface::fit_plane(grid.cloud, plane_options);
  const std::vector<cloud::DvlBeam> dvl = dvl_beams(truth);
  const surface::PlaneFit dvl_fit = surface::dvl_plane(dvl);
  write_all({{(dir / "dvl.json").string(), dvl_json(dvl)}});

  progress("meshing the scans", 0.2);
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

  progress("comparing the meshes with the scene", 0.3);
  const MeshAccuracy acc_organized = mesh_accuracy(truth, mesh_organized.mesh);
  const MeshAccuracy acc_unorganized = mesh_accuracy(truth, mesh_unorganized.mesh);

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
      {"dvl",
       {{"file", "dvl.json"},
        {"beams", dvl.size()},
        {"normal", to_json(dvl_fit.plane.m)},
        {"d", dvl_fit.plane.d},
        {"rms", dvl_fit.rms},
        {"flat", dvl_fit.flat}}},
      {"meshes",
       {{"organized", mesh_json("mesh_organized.ply", mesh_organized, acc_organized)},
        {"unorganized", mesh_json("mesh.ply", mesh_unorganized, acc_unorganized)}}}};
  // The operator's part: aim, plan, check. The plane path uses the fit above; the mesh
  // paths use the mosaic's mesh (the denser, wider of the two scans) as written to
  // mesh.ply, so that `aimpath plan` on the demo's files gives the same trajectories.
  progress("planning the operations and carrying them to the arm", 0.4);
  Operation op;
  SurfaceModel model;
  model.source = "mesh.ply";
  model.plane_fit = plane;
  model.mesh = path::make_mesh_surface(io::read_mesh(dir / "mesh.ply").mesh,
                                       path::mesh_surface_options_for(PlanOptions{}.orientation));
  op.set_surface(std::move(model));
  SurfaceOptions surface_options;
  surface_options.plane_fit = plane_options;
  op.set_surface_options(surface_options);
  summary["plans"] = plan_operations(op, dir, truth);
  progress("choosing a mode as auto would", 0.9);
  const auto [auto_mode, auto_reason] = auto_choice(op, truth);
  summary["auto"] = {{"mode", auto_mode}, {"reason", auto_reason}};
  summary["camera"] = {{"position", to_json(kCamera_V)}, {"aim_resolution_deg", kAimResolutionDeg}};
  write_all({{(dir / "summary.json").string(), summary.dump(2) + "\n"}});

  std::ostringstream report;

  report << "aimpath demo (seed " << args.seed << ") -> " << dir.string() << "/\n"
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
            << '\n'
            << "  dvl.json: " << dvl.size() << " beams of the DVL under the hull, " << fixed(kDvlBeamAngleDeg, 0)
            << " deg off the vertical; their plane: m = (" << fixed(dvl_fit.plane.m.x()) << ", "
            << fixed(dvl_fit.plane.m.y()) << ", " << fixed(dvl_fit.plane.m.z()) << "), d = "
            << fixed(dvl_fit.plane.d) << " m, residual " << mm(dvl_fit.rms) << " RMS\n";
  for (const auto& [name, result, acc] :
       {std::tuple{"mesh_organized.ply", &mesh_organized, acc_organized},
        std::tuple{"mesh.ply", &mesh_unorganized, acc_unorganized}}) {
    report << "  " << name << ": " << result->stats.triangles << " triangles, "
              << result->stats.boundary_loops << " boundary loops; vertices " << mm(acc.vertex_rms)
              << " RMS from the true surface (max " << mm(acc.vertex_max) << "), face centres "
              << mm(acc.centroid_rms) << " RMS\n";
  }
  report << "  camera at (" << fixed(kCamera_V.x(), 2) << ", " << fixed(kCamera_V.y(), 2) << ", "
            << fixed(kCamera_V.z(), 2) << ") m, aimed in steps of " << kAimResolutionDeg << " deg\n";
  for (const nlohmann::json& plan : summary["plans"]) {
    const nlohmann::json& truth_check = plan["against_truth"];
    double target_max = 0.0;
    for (const double e : truth_check["target_error"]) target_max = std::max(target_max, e);
    report << "  traj_" << plan["name"].get<std::string>() << ".{json,csv,svg}: "
              << plan["what"].get<std::string>() << "; " << plan["points"].get<std::size_t>()
              << " points, " << fixed(plan["length"].get<double>(), 2) << " m; targets within "
              << mm(target_max) << " of the aim; against the true surface: " << mm(truth_check["distance_rms"])
              << " RMS (max " << mm(truth_check["distance_max"]) << "), approach "
              << fixed(truth_check["angle_mean_deg"], 1) << " deg mean (max "
              << fixed(truth_check["angle_max_deg"], 1) << " deg) off the normal\n";
  }
  for (const nlohmann::json& plan : summary["plans"]) {
    const nlohmann::json& m = plan["motion"];
    report << "  arm, " << plan["name"].get<std::string>() << ": " << m["reachable_points"].get<std::size_t>()
              << " of " << m["points"].get<std::size_t>() << " points in reach";
    if (m["reachable_points"] != m["points"]) report << " (misses by up to " << mm(m["max_miss"]) << ")";
    if (m["valid"].get<bool>()) {
      report << "; valid: " << m["samples"].get<std::size_t>() << " samples, "
                << fixed(m["duration"].get<double>(), 1) << " s at " << fixed(m["speed"].get<double>() * 1e3, 1)
                << " mm/s";
      if (!m["min_clearance"].is_null()) report << ", clearance " << mm(m["min_clearance"]);
      if (m["slow_down_factor"].get<double>() < 1.0)
        report << " (slowed to " << fixed(100.0 * m["slow_down_factor"].get<double>(), 0)
                  << " % overall, where the joint limits ask)";
      report << " -> joints_" << plan["name"].get<std::string>() << ".json\n";
    } else {
      report << "; NOT valid, nothing for the controller: " << m["problem"].get<std::string>() << "\n";
    }
  }
  report << "  auto would choose " << auto_mode << " (" << auto_reason << ")\n";
  report << "  summary.json\n";
  if (args.progress) args.progress(Progress{"demo", "", 1.0, false});
  return report.str();
}

}  // namespace aimpath::operation
