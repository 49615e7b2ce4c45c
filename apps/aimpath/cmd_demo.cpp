// aimpath demo: the built-in scene (seabed, rough patch, pipe) scanned by a multibeam
// sonar and by a dense mosaic, the seabed plane fitted, both scans meshed, and the meshes
// compared with the analytic ground truth. Writes its files into --out.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>

#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/scene/sampling.hpp"
#include "aimpath/scene/scene.hpp"
#include "aimpath/surface/mesher.hpp"
#include "aimpath/surface/plane_fit.hpp"
#include "cli_common.hpp"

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
  std::cout << "  summary.json\n" << std::flush;
  return kExitOk;
}

}  // namespace

Command make_demo_command(CLI::App& parent) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* app = parent.add_subcommand(
      "demo", "Scan the built-in seabed scene (with a pipe), fit the plane, mesh both scans, "
              "compare with the ground truth");
  app->add_option("--out", args->out_dir, "Output directory (created if missing)")->capture_default_str();
  app->add_option("--seed", args->seed, "Seed of the scene's rough patch and of the scans' noise")
      ->capture_default_str();
  return Command{app, [args]() -> int { return run_demo(*args); }};
}

}  // namespace aimpath::cli
