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
#include "mesher_args.hpp"

namespace aimpath::cli {
namespace {

struct MeshArgs {
  std::string cloud_path;
  std::string output_path;
  MesherArgs mesher;
  std::string transform;
  bool level = false;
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
          {"max_edge", s.max_edge},
          {"spacing_factor", s.spacing_factor}};
}

bool has_ply_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".ply";
}

int run_mesh(const MeshArgs& args) {
  check_outputs({{"CLOUD", args.cloud_path}}, {{"-o", args.output_path}});
  if (!has_ply_extension(args.output_path))
    throw UsageError("--output: meshes are written as PLY; give a .ply file name, got '" +
                     args.output_path + "'");
  // Options first: a usage error must not cost a file read.
  const surface::MeshOptions options = mesher_options(args.mesher);
  io::LoadOptions load;
  if (!args.transform.empty()) load.X_VS = parse_transform_option(args.transform);
  load.X_VS = scan_transform(args.transform, args.level, args.cloud_path);

  ProgressPrinter progress;  // stderr, for a mesh over a second (--quiet: none)
  progress.update({"mesh", "reading the cloud", 0.0, true});
  const io::CloudLoad loaded = io::read_cloud(args.cloud_path, load);
  for (const std::string& w : loaded.warnings) warn(w);  // the reader names the file
  progress.update({"mesh", "meshing", 0.3, true});
  const surface::MeshResult result = mesh_cloud(loaded.cloud, options, args.cloud_path);
  progress.update({"mesh", "writing the mesh", 0.9, true});
  io::write_ply(args.output_path, result.mesh,
                args.ascii ? io::PlyEncoding::kAscii : io::PlyEncoding::kBinaryLittleEndian);
  progress.update({"mesh", "", 1.0, false});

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
  else if (s.spacing_factor > 0.0)
    summary << s.spacing_factor << " x local spacing";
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
      ->required()
      ->check(output_file());
  add_mesher_options(app, args->mesher);
  app->add_option("--transform", args->transform, kTransformHelp);
  app->add_flag("--level", args->level, kLevelHelp);
  app->add_flag("--ascii", args->ascii, "Write ASCII PLY (default binary little-endian)");
  app->add_flag("--json", args->json, "Also print the summary as JSON on stdout");
  return Command{app, [args]() -> int { return run_mesh(*args); }};
}

}  // namespace aimpath::cli
