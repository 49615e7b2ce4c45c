#include "aimpath/path/quality.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/core/geometry.hpp"

namespace aimpath::path {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

double angle_between_unit(const Vec3& a, const Vec3& b) {
  // atan2 of |a × b| and a·b keeps precision near 0 where acos loses it
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void check_standoff(double standoff) {
  if (!std::isfinite(standoff)) {
    throw InputError("quality: standoff must be finite, found " + std::to_string(standoff));
  }
}

// Max and mean over the points on the surface; bridge points (straight joins over a gap,
// off the surface by design) are summarised apart.
void summarise(QualityReport& report, const Trajectory& trajectory) {
  const std::size_t n = report.distance.size();
  double sum_d = 0.0, sum_a = 0.0;
  std::size_t on_surface = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double angle_deg = report.angle_rad[i] * kDegPerRad;
    if (i < trajectory.points.size() && trajectory.points[i].bridge) {
      ++report.bridge_points;
      report.bridge_max_distance = std::max(report.bridge_max_distance, report.distance[i]);
      report.bridge_max_angle_deg = std::max(report.bridge_max_angle_deg, angle_deg);
      continue;
    }
    ++on_surface;
    report.max_distance = std::max(report.max_distance, report.distance[i]);
    report.max_angle_deg = std::max(report.max_angle_deg, angle_deg);
    sum_d += report.distance[i];
    sum_a += report.angle_rad[i];
  }
  if (on_surface == 0) return;
  report.mean_distance = sum_d / static_cast<double>(on_surface);
  report.mean_angle_deg = sum_a / static_cast<double>(on_surface) * kDegPerRad;
}

struct Closest {
  double distance = std::numeric_limits<double>::infinity();
  std::uint32_t triangle = 0;
  Vec3 point = Vec3::Zero();
};

// The nearest triangle of the measured mesh (the faces over surface.measured_vertices, or
// mesh.vertices when not smoothed): best-first over the BVH of the planning mesh, whose
// boxes, grown by the farthest smoothing shift, bound the measured triangles too. Exact.
class NearestFace {
 public:
  explicit NearestFace(const MeshSurface& surface)
      : surface_(surface),
        vertices_(surface.measured_vertices.empty() ? surface.mesh.vertices
                                                    : surface.measured_vertices),
        slack_(surface.measured_shift) {}

  // own: the face the point was planned on, if any: it wins a tie (a point on an edge
  // is on both faces; its approach was taken from its own).
  Closest find(const Vec3& p, std::optional<std::uint32_t> own) {
    Closest best;
    if (own && *own < surface_.mesh.num_faces()) visit(*own, p, best);
    surface_.bvh.visit_nearest(p, slack_, best.distance, [&](std::uint32_t f) {
      visit(f, p, best);
      return best.distance;
    });
    return best;
  }

  // The measured face's outward unit normal (the planning mesh's where it is degenerate).
  Vec3 face_normal(std::uint32_t f) const {
    const Face& face = surface_.mesh.faces[f];
    const Vec3 cross = (vertices_[face[1]] - vertices_[face[0]]).cross(vertices_[face[2]] - vertices_[face[0]]);
    return cross.norm() > 0.0 ? Vec3(cross.normalized()) : surface_.face_normals[f];
  }

 private:
  void visit(std::uint32_t f, const Vec3& p, Closest& best) const {
    const Face& face = surface_.mesh.faces[f];
    const Vec3 c = closest_point_on_triangle(p, vertices_[face[0]], vertices_[face[1]], vertices_[face[2]]);
    const double d = (c - p).norm();
    if (d < best.distance) best = Closest{d, f, c};
  }

  const MeshSurface& surface_;
  const std::vector<Vec3>& vertices_;
  double slack_ = 0.0;
};

}  // namespace

QualityReport evaluate_quality(const Plane& plane, const Trajectory& trajectory, double standoff) {
  check_standoff(standoff);
  QualityReport report;
  report.distance.reserve(trajectory.points.size());
  report.angle_rad.reserve(trajectory.points.size());
  for (const auto& pt : trajectory.points) {
    // the tool stands off on the vehicle side, where m·p − d < 0
    report.distance.push_back(std::abs(plane.signed_distance(pt.p) + standoff));
    report.angle_rad.push_back(angle_between_unit(pt.a, plane.m));
  }
  summarise(report, trajectory);
  return report;
}

QualityReport evaluate_quality(const MeshSurface& surface, const Trajectory& trajectory,
                               double standoff, Orientation orientation) {
  check_standoff(standoff);
  QualityReport report;
  report.distance.reserve(trajectory.points.size());
  report.angle_rad.reserve(trajectory.points.size());
  NearestFace nearest(surface);
  const bool accuracy = orientation == Orientation::kSurface && !surface.accuracy.noise.empty();
  for (const auto& pt : trajectory.points) {
    const Closest c = nearest.find(pt.p, pt.triangle);
    if (!std::isfinite(c.distance)) {
      throw ProcessingError("quality: the surface has no triangle to measure against");
    }
    report.distance.push_back(std::abs(c.distance - standoff));
    const Vec3 inward = orientation == Orientation::kFace
                            ? Vec3(-nearest.face_normal(c.triangle))
                            : Vec3(-outward_normal(surface, c.triangle, c.point, orientation));
    report.angle_rad.push_back(angle_between_unit(pt.a, inward));
    if (accuracy) {
      // the accuracy of the model where the point was planned (its own face), else at
      // the nearest point
      const bool own = pt.triangle && *pt.triangle < surface.mesh.num_faces();
      const std::uint32_t f = own ? *pt.triangle : c.triangle;
      const Vec3& at = own ? pt.p : c.point;
      const SurfaceAccuracy& acc = surface.accuracy;
      report.noise.push_back(interpolate_at(surface, f, at, acc.noise));
      report.position_sigma.push_back(interpolate_at(surface, f, at, acc.position_sigma));
      report.angle_sigma_rad.push_back(interpolate_at(surface, f, at, acc.angle_sigma_rad));
    }
  }
  summarise(report, trajectory);
  if (accuracy && !report.noise.empty()) {
    report.has_accuracy = true;
    std::vector<double> sorted = report.noise;
    const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
    std::nth_element(sorted.begin(), mid, sorted.end());
    report.noise_median = *mid;
    double sp = 0.0, sa = 0.0;
    for (std::size_t i = 0; i < report.noise.size(); ++i) {
      sp += report.position_sigma[i] * report.position_sigma[i];
      sa += report.angle_sigma_rad[i] * report.angle_sigma_rad[i];
      report.position_sigma_max = std::max(report.position_sigma_max, report.position_sigma[i]);
      report.angle_sigma_max_deg = std::max(report.angle_sigma_max_deg, report.angle_sigma_rad[i] * kDegPerRad);
    }
    const double n = static_cast<double>(report.noise.size());
    report.position_sigma_rms = std::sqrt(sp / n);
    report.angle_sigma_rms_deg = std::sqrt(sa / n) * kDegPerRad;
  }
  return report;
}

std::vector<std::string> accuracy_warnings(const MeshSurface& surface, const QualityReport& report) {
  std::vector<std::string> out;
  if (!report.has_accuracy) return out;
  const SurfaceAccuracy& acc = surface.accuracy;
  char line[320];
  if (acc.automatic_radius && acc.needed_radius > acc.radius * (1.0 + 1e-9)) {
    std::snprintf(line, sizeof line,
                  "surface: the scan is too noisy for the tool: noise %.1f mm at %.1f mm spacing "
                  "needs a normal radius of %.1f cm, capped at %.1f cm",
                  acc.noise_median * 1e3, acc.spacing * 1e3, acc.needed_radius * 1e2, acc.radius * 1e2);
    out.emplace_back(line);
  }
  if (report.angle_sigma_rms_deg > kAccuracyWarnAngleDeg) {
    std::snprintf(line, sizeof line,
                  "surface: the scan is too noisy or sparse for the tool: approach axis uncertain by "
                  "%.1f deg RMS (max %.1f deg) > %.1f deg, position by %.1f mm RMS",
                  report.angle_sigma_rms_deg, report.angle_sigma_max_deg, kAccuracyWarnAngleDeg,
                  report.position_sigma_rms * 1e3);
    out.emplace_back(line);
  }
  // An exact mesh (a model, not a scan: no measurable noise) is its faces between the
  // vertices; a scan's surface between its points is unknown at the tool's scale.
  constexpr double kExactNoise = 1e-6;  // metres, far below any sonar's noise
  if (acc.tool_radius > 0.0 && acc.spacing > 2.0 * acc.tool_radius && acc.noise_median > kExactNoise) {
    std::snprintf(line, sizeof line,
                  "surface: the scan is too sparse for the tool: %.1f mm between points, more than "
                  "the tool footprint's diameter %.1f mm (the tool can sit between them)",
                  acc.spacing * 1e3, 2e3 * acc.tool_radius);
    out.emplace_back(line);
  }
  return out;
}

}  // namespace aimpath::path
