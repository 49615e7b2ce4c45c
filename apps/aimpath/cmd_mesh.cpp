// aimpath mesh: a cloud file to a triangle mesh (PLY), organized by its grid or by 2.5D
// Delaunay; a summary of what was kept and dropped on stderr.
#include <algorithm>
#include <cctype>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/surface/mesher.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct MeshArgs {
  std::string cloud_path;
  std::string output_path;
  std::string method = "auto";
  std::optional<double> max_edge;
  std::optional<double> voxel;
  std::string outliers;
  std::string view;
  std::string sensor;
  std::optional<double> discontinuity;
  std::string transform;
  bool ascii = false;
  bool json = false;
};

nlohmann::json stats_json(const surface::MeshStats& s) {
  return {{"method", std::string(surface::to_string(s.method))},
          {"points_in", s.points_in},
          {"points_used", s.points_used},
          {"points_dropped", s.points_dropped},
          {"points_invalid", s.points_invalid},
          {"points_outliers", s.points_outliers},
          {"points_downsampled", s.points_downsampled},
          {"triangles", s.triangles},
          {"dropped_degenerate", s.dropped_degenerate},
          {"dropped_long_edges", s.dropped_long_edges},
          {"boundary_loops", s.boundary_loops},
          {"max_edge", s.max_edge}};
}

bool has_ply_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".ply";
}

surface::MeshOptions mesh_options(const MeshArgs& args) {
  surface::MeshOptions options;
  options.method = surface::parse_mesh_method(args.method);
  options.max_edge = args.max_edge;
  options.voxel_size = args.voxel;
  if (!args.outliers.empty()) {
    const auto [k, std_ratio] = parse_outlier_spec(args.outliers, "--outliers");
    options.outlier_k = k;
    options.outlier_std_ratio = std_ratio;
  }
  if (!args.view.empty()) {
    options.view_V = parse_vec3(args.view, "--view");
    if (options.view_V.norm() == 0.0) throw UsageError("--view: the direction must not be 0,0,0");
  }
  if (!args.sensor.empty()) options.p_VS = parse_vec3(args.sensor, "--sensor");
  if (args.discontinuity) options.discontinuity_k = *args.discontinuity;
  return options;
}

int run_mesh(const MeshArgs& args) {
  if (!has_ply_extension(args.output_path))
    throw UsageError("--output: meshes are written as PLY; give a .ply file name, got '" +
                     args.output_path + "'");
  // Options first: a usage error must not cost a file read.
  const surface::MeshOptions options = mesh_options(args);
  io::LoadOptions load;
  if (!args.transform.empty()) load.X_VS = parse_transform_option(args.transform);

  const io::CloudLoad loaded = io::read_cloud(args.cloud_path, load);
  for (const std::string& w : loaded.warnings) warn(w);  // the reader names the file
  const surface::MeshResult result = surface::build_mesh(loaded.cloud, options);
  io::write_ply(args.output_path, result.mesh,
                args.ascii ? io::PlyEncoding::kAscii : io::PlyEncoding::kBinaryLittleEndian);

  const surface::MeshStats& s = result.stats;
  std::ostringstream summary;
  summary << "points: " << loaded.points_read << " read";
  if (loaded.dropped_nonfinite > 0) summary << " (" << loaded.dropped_nonfinite << " non-finite dropped)";
  summary << ", " << s.points_used << " used, " << s.points_dropped << " dropped (" << s.points_invalid
          << " invalid, " << s.points_outliers << " outliers, " << s.points_downsampled
          << " downsampled)\n";
  summary << "mesh: " << s.triangles << " triangles, " << s.boundary_loops << " boundary loops, method "
          << surface::to_string(s.method) << ", max edge ";
  if (s.max_edge > 0.0)
    summary << s.max_edge << " m";
  else
    summary << "none";
  summary << " (dropped " << s.dropped_degenerate << " degenerate, " << s.dropped_long_edges
          << " long-edge triangles)\n";
  summary << "wrote " << args.output_path << '\n';
  std::cerr << summary.str() << std::flush;

  if (args.json) {
    nlohmann::json out = stats_json(s);
    out = {{"format", "aimpath.mesh-summary/1"},
           {"frame", "vehicle"},
           {"input", args.cloud_path},
           {"output", args.output_path},
           {"points_read", loaded.points_read},
           {"stats", out}};
    print_json(std::cout, out);
  }
  return kExitOk;
}

}  // namespace

Command make_mesh_command(CLI::App& parent) {
  auto args = std::make_shared<MeshArgs>();
  CLI::App* app = parent.add_subcommand(
      "mesh", "Mesh a point cloud into a triangle PLY (organized grid or 2.5D Delaunay)");
  app->add_option("CLOUD", args->cloud_path,
                  "Point cloud (.ply .pcd .xyz .csv .txt, or a mesh's vertices)")
      ->required();
  app->add_option("-o,--output", args->output_path, "Output mesh (.ply), written atomically")
      ->required();
  app->add_option("--method", args->method,
                  "auto (organized grid when the cloud is organized, else Delaunay) | organized | delaunay")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "organized", "delaunay"}));
  app->add_option("--max-edge", args->max_edge,
                  "Longest edge kept, metres (Delaunay default: 3 x median edge; organized: none)")
      ->check(positive_finite());
  app->add_option("--voxel", args->voxel,
                  "Voxel-downsample first, cube edge in metres (makes the cloud unorganized)")
      ->check(positive_finite());
  app->add_option("--outliers", args->outliers,
                  "Statistical outlier removal first: K,STD (K neighbours, STD standard deviations)");
  app->add_option("--view", args->view,
                  "Delaunay: direction the sensor looks along, x,y,z (default 0,0,-1)");
  app->add_option("--sensor", args->sensor,
                  "Organized: sensor origin in the vehicle frame, x,y,z (default 0,0,0)");
  app->add_option("--discontinuity", args->discontinuity,
                  "Organized: depth-discontinuity factor k (default 5)")
      ->check(positive_finite());
  app->add_option("--transform", args->transform,
                  "Frame of the file: ned | frd | identity | 16 numbers (row-major 4x4 X_VS)");
  app->add_flag("--ascii", args->ascii, "Write ASCII PLY (default binary little-endian)");
  app->add_flag("--json", args->json, "Also print the summary as JSON on stdout");
  return Command{app, [args]() -> int { return run_mesh(*args); }};
}

}  // namespace aimpath::cli
