#include "aimpath/surface/mesher.hpp"

#include <cmath>
#include <string>
#include <utility>

#include "aimpath/cloud/outlier_removal.hpp"
#include "aimpath/cloud/voxel_grid.hpp"
#include "aimpath/core/error.hpp"
#include "mesh_detail.hpp"

namespace aimpath::surface {

std::string_view to_string(MeshMethod method) {
  switch (method) {
    case MeshMethod::kAuto: return "auto";
    case MeshMethod::kOrganized: return "organized";
    case MeshMethod::kDelaunay: return "delaunay";
  }
  return "unknown";
}

MeshMethod parse_mesh_method(std::string_view text) {
  for (MeshMethod m : {MeshMethod::kAuto, MeshMethod::kOrganized, MeshMethod::kDelaunay}) {
    if (text == to_string(m)) return m;
  }
  throw InputError("--method: must be auto, organized or delaunay, got '" + std::string(text) + "'");
}

namespace {

std::size_t count_finite(const PointCloud& cloud) {
  std::size_t n = 0;
  for (const Vec3& p : cloud.points) n += p.allFinite();
  return n;
}

MeshResult mesh_clean(const PointCloud& cloud, const MeshOptions& options, const Vec3& sensor_V) {
  MeshMethod method = options.method;
  if (method == MeshMethod::kAuto) method = cloud.organized() ? MeshMethod::kOrganized : MeshMethod::kDelaunay;
  if (method == MeshMethod::kOrganized) {
    OrganizedMeshOptions organized;
    organized.p_VS = options.p_VS.value_or(sensor_V);
    organized.discontinuity_k = options.discontinuity_k;
    organized.max_edge = options.max_edge;
    organized.compute_boundary_loops = options.compute_boundary_loops;
    return mesh_organized(cloud, organized);
  }
  DelaunayMeshOptions delaunay;
  delaunay.view_V = options.view_V;
  delaunay.max_edge = options.max_edge;
  delaunay.spacing_factor = options.spacing_factor;
  delaunay.compute_boundary_loops = options.compute_boundary_loops;
  delaunay.compute_topology = options.compute_topology;
  delaunay.compute_vertex_normals = options.compute_vertex_normals;
  return mesh_delaunay(cloud, delaunay);
}

}  // namespace

MeshResult build_mesh(const PointCloud& cloud, const MeshOptions& options) {
  detail::require_positive("--voxel", options.voxel_size);
  if (!std::isfinite(options.outlier_std_ratio)) {
    throw InputError("--outliers: the STD ratio must be finite, got " + detail::format_number(options.outlier_std_ratio));
  }
  if (options.voxel_size && options.method == MeshMethod::kOrganized) {
    throw InputError("--voxel: voxel downsampling makes the cloud unorganized; use --method delaunay or auto");
  }
  if (!options.voxel_size && options.outlier_k == 0) return mesh_clean(cloud, options, cloud.sensor_V);

  // Outlier removal first: downsampling would average an outlier into a voxel centroid.
  const std::size_t finite_in = count_finite(cloud);
  std::size_t outliers = 0;
  PointCloud cleaned;
  const PointCloud* source = &cloud;
  if (options.outlier_k > 0) {
    cloud::OutlierRemoval removal = cloud::remove_statistical_outliers(cloud, options.outlier_k, options.outlier_std_ratio);
    outliers = removal.removed;
    cleaned = std::move(removal.cloud);
    source = &cleaned;
  }
  std::size_t downsampled = 0;
  if (options.voxel_size) {
    PointCloud voxels = cloud::voxel_downsample(*source, *options.voxel_size);
    downsampled = finite_in - outliers - voxels.size();
    cleaned = std::move(voxels);
    source = &cleaned;
  }

  MeshResult result = mesh_clean(*source, options, cloud.sensor_V);
  MeshStats& stats = result.stats;
  stats.points_in = cloud.size();
  stats.points_invalid = cloud.size() - finite_in;
  stats.points_outliers = outliers;
  stats.points_downsampled = downsampled;
  stats.points_dropped = stats.points_in - stats.points_used;
  return result;
}

MeshResult build_mesh(const PointCloud& cloud, const MeshOptions& options, std::string_view source) {
  try {
    return build_mesh(cloud, options);
  } catch (const InputError& e) {
    throw InputError(std::string(source) + ": " + e.what());
  } catch (const ProcessingError& e) {
    throw ProcessingError(std::string(source) + ": " + e.what());
  }
}

}  // namespace aimpath::surface
