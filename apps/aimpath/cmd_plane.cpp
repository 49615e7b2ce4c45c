// aimpath plane: the seabed plane (paper Eq. (1)) of a cloud (RANSAC + least squares) or
// of DVL beams, printed as JSON on stdout.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "aimpath/cloud/dvl_beams.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/surface/dvl_plane.hpp"
#include "aimpath/surface/plane_fit.hpp"
#include "cli_common.hpp"

namespace aimpath::cli {
namespace {

struct PlaneArgs {
  std::string cloud_path;
  std::string dvl_path;
  std::string transform;
  bool level = false;
  std::optional<double> threshold;
  std::uint64_t seed = 1;
  double flat_rms = 0.01;
};

nlohmann::json plane_json(const surface::PlaneFit& fit) {
  nlohmann::json j;
  j["format"] = "aimpath.plane/1";
  j["frame"] = "vehicle";
  j["normal"] = to_json(fit.plane.m);
  j["d"] = fit.plane.d;
  j["rms"] = fit.rms;
  j["max_abs_residual"] = fit.max_abs_residual;
  j["inliers"] = fit.inliers;
  j["points"] = fit.points;
  j["inlier_fraction"] = fit.inlier_fraction();
  j["inlier_threshold"] = fit.inlier_threshold;
  j["noise_sigma"] = fit.noise_sigma;
  j["centroid"] = to_json(fit.centroid);
  j["flat"] = fit.flat;
  return j;
}

int run_plane(const PlaneArgs& args) {
  nlohmann::json out;
  if (!args.dvl_path.empty()) {
    const auto beams = cloud::read_dvl_json(args.dvl_path);
    surface::DvlPlaneOptions options;
    options.flat_rms = args.flat_rms;
    // The beams' errors name them by JSON path; the file makes the message complete.
    const surface::PlaneFit fit = [&] {
      try {
        return surface::dvl_plane(beams, options);
      } catch (const InputError& e) {
        throw InputError(args.dvl_path + ": " + e.what());
      }
    }();
    out = plane_json(fit);
    out["source"] = "dvl";
    out["file"] = args.dvl_path;
    out["residuals"] = fit.residuals;
  } else {
    io::LoadOptions load;
    load.X_VS = scan_transform(args.transform, args.level, args.cloud_path);
    const io::CloudLoad loaded = io::read_cloud(args.cloud_path, load);
    for (const std::string& w : loaded.warnings) warn(w);  // the reader names the file
    surface::PlaneFitOptions options;
    options.seed = args.seed;
    options.flat_rms = args.flat_rms;
    if (args.threshold) options.inlier_threshold = *args.threshold;
    const surface::PlaneFit fit = surface::fit_plane(loaded.cloud, options);
    out = plane_json(fit);
    out["source"] = "cloud";
    out["file"] = args.cloud_path;
    out["points_read"] = loaded.points_read;
    out["dropped_nonfinite"] = loaded.dropped_nonfinite;
    out["invalid_kept"] = loaded.invalid_kept;
  }
  print_json(std::cout, out);
  return kExitOk;
}

}  // namespace

Command make_plane_command(CLI::App& parent) {
  auto args = std::make_shared<PlaneArgs>();
  CLI::App* app = parent.add_subcommand(
      "plane", "Fit the seabed plane m·p = d (paper Eq. 1) to a cloud or DVL beams; JSON on stdout");
  auto* cloud = app->add_option("CLOUD", args->cloud_path,
                                "Point cloud (.ply .pcd .xyz .csv .txt, or a mesh's vertices)");
  auto* dvl = app->add_option("--dvl", args->dvl_path,
                              "DVL beams JSON instead of a cloud (plane through the bottom points, "
                              "with per-beam residuals)");
  cloud->excludes(dvl);
  auto* transform = app->add_option("--transform", args->transform, kTransformHelp);
  transform->excludes(dvl);
  app->add_flag("--level", args->level, kLevelHelp)->excludes(dvl);
  auto* threshold = app->add_option("--threshold", args->threshold,
                                    "RANSAC inlier distance, metres (default: from a robust noise estimate)")
                        ->check(positive_finite());
  threshold->excludes(dvl);
  app->add_option("--seed", args->seed, "RANSAC seed (same seed, same fit)")
      ->capture_default_str()
      ->excludes(dvl);
  app->add_option("--flat-rms", args->flat_rms,
                  "Flat for the tool when the RMS residual is at most this, metres (and at least "
                  "80 % of the points are inliers)")
      ->capture_default_str()
      ->check(positive_finite());
  return Command{app, [args]() -> int {
                   if (args->cloud_path.empty() && args->dvl_path.empty())
                     throw UsageError("plane: give a CLOUD file or --dvl DVL.json (see --help)");
                   return run_plane(*args);
                 }};
}

}  // namespace aimpath::cli
