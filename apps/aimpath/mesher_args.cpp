#include "mesher_args.hpp"

#include "aimpath/core/error.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {

bool MesherArgs::any_given() const {
  return method != "auto" || max_edge || voxel || !outliers.empty() || !view.empty() || !sensor.empty() ||
         discontinuity;
}

void add_mesher_options(CLI::App* app, MesherArgs& args) {
  app->add_option("--method", args.method,
                  "auto (organized grid when the cloud is organized, else Delaunay) | organized | delaunay")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "organized", "delaunay"}));
  app->add_option("--max-edge", args.max_edge,
                  "Longest edge kept in 3D, metres (Delaunay default: no one length, an edge is kept up to 5 x the local "
                  "spacing of the points around it; organized: none)")
      ->check(positive_finite());
  app->add_option("--voxel", args.voxel,
                  "Voxel-downsample first, cube edge in metres (makes the cloud unorganized)")
      ->check(positive_finite());
  app->add_option("--outliers", args.outliers,
                  "Statistical outlier removal first: K,STD (K neighbours, STD standard deviations)");
  app->add_option("--view", args.view, "Delaunay: direction the sensor looks along, x,y,z (default 0,0,-1)");
  app->add_option("--sensor", args.sensor, "Organized: sensor origin in the vehicle frame, x,y,z (default 0,0,0)");
  app->add_option("--discontinuity", args.discontinuity, "Organized: depth-discontinuity factor k (default 5)")
      ->check(positive_finite());
}

surface::MeshOptions mesher_options(const MesherArgs& args) {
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

surface::MeshResult mesh_cloud(const PointCloud& cloud, const surface::MeshOptions& options,
                               const std::string& source) {
  try {
    return surface::build_mesh(cloud, options);
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  } catch (const ProcessingError& e) {
    throw ProcessingError(source + ": " + e.what());
  }
}

}  // namespace aimpath::cli
