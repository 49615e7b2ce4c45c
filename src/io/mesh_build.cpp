// Turning what a reader found into the stage's result types: NaN handling for clouds,
// triangulation and removal of degenerate and duplicate faces for meshes, and the load
// transform.
#include "mesh_build.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>

namespace aimpath::io::detail {
namespace {

struct FaceKeyHash {
  std::size_t operator()(const Face& f) const {
    std::uint64_t h = 1469598103934665603ull;
    for (std::uint32_t v : f) h = (h ^ v) * 1099511628211ull;
    return static_cast<std::size_t>(h);
  }
};

bool finite(const Vec3& p) { return p.allFinite(); }

bool zero_area(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double twice_area = (b - a).cross(c - a).norm();
  const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  return !(twice_area > kDegenerateAreaRel * longest2);
}

}  // namespace

CloudLoad finish_cloud(const FileBuffer& file, RawData&& raw, const LoadOptions& options) {
  CloudLoad out;
  out.points_read = raw.points.size();
  out.warnings = std::move(raw.warnings);
  PointCloud& cloud = out.cloud;
  const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  if (raw.height > 1) {
    cloud.points = std::move(raw.points);
    for (Vec3& p : cloud.points)
      if (!finite(p)) {
        p = nan;
        ++out.invalid_kept;
      }
    cloud.width = raw.width;
    cloud.height = raw.height;
  } else {
    cloud.points = std::move(raw.points);
    const auto end = std::remove_if(cloud.points.begin(), cloud.points.end(), [](const Vec3& p) { return !finite(p); });
    out.dropped_nonfinite = static_cast<std::size_t>(cloud.points.end() - end);
    cloud.points.erase(end, cloud.points.end());
    cloud.width = cloud.points.size();
    cloud.height = 1;
  }
  if (out.points_read == out.dropped_nonfinite + out.invalid_kept) {
    fail(file, "", out.points_read == 0 ? "no finite points (the file holds no points)"
                                        : "no finite points (all " + std::to_string(out.points_read) +
                                              " points have NaN or Inf coordinates)");
  }
  if (out.dropped_nonfinite > 0)
    out.warnings.push_back(file.name + ": dropped " + std::to_string(out.dropped_nonfinite) + " of " +
                           std::to_string(out.points_read) + " points with NaN or Inf coordinates");
  if (out.invalid_kept > 0)
    out.warnings.push_back(file.name + ": " + std::to_string(out.invalid_kept) + " of " +
                           std::to_string(out.points_read) + " points of the organized " +
                           std::to_string(cloud.width) + "x" + std::to_string(cloud.height) +
                           " grid are invalid (NaN or Inf), kept in place as NaN");
  cloud.sensor_V = raw.sensor_S;
  if (options.X_VS) {
    const Iso3& X_VS = *options.X_VS;
    for (Vec3& p : cloud.points)
      if (finite(p)) p = X_VS * p;
    cloud.sensor_V = X_VS * raw.sensor_S;
  }
  return out;
}

MeshLoad finish_mesh(const FileBuffer& file, RawData&& raw, const LoadOptions& options) {
  MeshLoad out;
  out.warnings = std::move(raw.warnings);
  out.faces_read = raw.num_polygons();
  const std::vector<Vec3>& v = raw.points;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!finite(v[i])) fail(file, "", "vertex " + std::to_string(i) + ": non-finite coordinate");
  if (out.faces_read == 0) fail(file, "", "no faces (a mesh needs at least one polygon)");

  std::unordered_set<Face, FaceKeyHash> seen;
  seen.reserve(out.faces_read * 2);
  std::vector<Face>& faces = out.mesh.faces;
  faces.reserve(out.faces_read);
  std::size_t polygons = 0;
  auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    if (a == b || b == c || a == c || zero_area(v[a], v[b], v[c])) {
      ++out.dropped_degenerate;
      return;
    }
    Face key{a, b, c};
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) {
      ++out.dropped_duplicate;
      return;
    }
    faces.push_back({a, b, c});
  };
  for (std::size_t k = 0; k < raw.num_polygons(); ++k) {
    const std::size_t s = raw.starts[k], n = raw.starts[k + 1] - s;
    if (n < 3) {
      ++out.dropped_degenerate;
      continue;
    }
    if (n > 3) ++polygons;
    for (std::size_t j = 1; j + 1 < n; ++j) add(raw.corners[s], raw.corners[s + j], raw.corners[s + j + 1]);
  }
  if (polygons > 0)
    out.warnings.push_back(file.name + ": split " + std::to_string(polygons) +
                           " polygons with more than 3 vertices into triangle fans");
  if (out.dropped_degenerate > 0)
    out.warnings.push_back(file.name + ": dropped " + std::to_string(out.dropped_degenerate) +
                           " degenerate faces (repeated vertex or zero area)");
  if (out.dropped_duplicate > 0)
    out.warnings.push_back(file.name + ": dropped " + std::to_string(out.dropped_duplicate) +
                           " duplicate faces (same vertices as an earlier face)");
  if (faces.empty()) fail(file, "", "no faces left after dropping degenerate and duplicate ones");

  out.mesh.vertices = std::move(raw.points);
  if (!raw.normals.empty()) {
    bool all_unit = true;
    for (Vec3& n : raw.normals) {
      const double len = n.norm();
      if (!(len > 0.0) || !std::isfinite(len)) {
        all_unit = false;
        break;
      }
      if (len != 1.0) n /= len;
    }
    if (all_unit) out.mesh.vertex_normals = std::move(raw.normals);
    else out.warnings.push_back(file.name + ": vertex normals ignored (a zero or non-finite normal)");
  }
  if (options.X_VS) {
    const Iso3& X_VS = *options.X_VS;
    for (Vec3& p : out.mesh.vertices) p = X_VS * p;
    for (Vec3& n : out.mesh.vertex_normals) n = X_VS.linear() * n;
  }
  return out;
}

}  // namespace aimpath::io::detail
