#include "aimpath/operation/truth.hpp"

#include <algorithm>
#include <cmath>

namespace aimpath::operation {

MeshAccuracy mesh_accuracy(const scene::Scene& truth, const TriangleMesh& mesh) {
  MeshAccuracy a;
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

PathAccuracy path_accuracy(const scene::Scene& truth, const path::Trajectory& trajectory,
                           std::span<const Vec3> aimed_V) {
  PathAccuracy c;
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

}  // namespace aimpath::operation
