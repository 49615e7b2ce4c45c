// The mesher's options as `aimpath mesh` and `aimpath plan` take them, registered and
// turned into surface::MeshOptions in one place.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

#include "aimpath/surface/mesher.hpp"

namespace aimpath::cli {

struct MesherArgs {
  std::string method = "auto";
  std::optional<double> max_edge;
  std::optional<double> voxel;
  std::string outliers;
  std::string view;
  std::string sensor;
  std::optional<double> discontinuity;

  /// True when any option differs from its default (plan: only a cloud is meshed).
  bool any_given() const;
};

/// Adds --method, --max-edge, --voxel, --outliers, --view, --sensor, --discontinuity.
void add_mesher_options(CLI::App* app, MesherArgs& args);

/// The options for surface::build_mesh; throws UsageError naming the option.
surface::MeshOptions mesher_options(const MesherArgs& args);

/// surface::build_mesh on the cloud read from source, its errors prefixed with source.
surface::MeshResult mesh_cloud(const PointCloud& cloud, const surface::MeshOptions& options,
                               const std::string& source);

}  // namespace aimpath::cli
