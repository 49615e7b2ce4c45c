#include "aimpath/path/quality.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "aimpath/core/error.hpp"
#include "triangle_geometry.hpp"

namespace aimpath::path {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// Faces examined per point at most: the search is local; a point so far from the surface
// that more are in reach is reported with the best distance found.
constexpr std::size_t kMaxFacesPerPoint = 20000;

double angle_between_unit(const Vec3& a, const Vec3& b) {
  // atan2 of |a × b| and a·b keeps precision near 0 where acos loses it
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void check_standoff(double standoff) {
  if (!std::isfinite(standoff)) {
    throw InputError("quality: standoff must be finite, found " + std::to_string(standoff));
  }
}

void summarise(QualityReport& report) {
  const std::size_t n = report.distance.size();
  if (n == 0) return;
  double sum_d = 0.0, sum_a = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    report.max_distance = std::max(report.max_distance, report.distance[i]);
    report.max_angle_deg = std::max(report.max_angle_deg, report.angle_rad[i] * kDegPerRad);
    sum_d += report.distance[i];
    sum_a += report.angle_rad[i];
  }
  report.mean_distance = sum_d / static_cast<double>(n);
  report.mean_angle_deg = sum_a / static_cast<double>(n) * kDegPerRad;
}

struct Closest {
  double distance = std::numeric_limits<double>::infinity();
  std::uint32_t triangle = 0;
  Vec3 point = Vec3::Zero();
};

class NearestFace {
 public:
  explicit NearestFace(const MeshSurface& surface)
      : surface_(surface), mark_(surface.mesh.num_faces(), 0) {}

  Closest find(const Vec3& p, const TrajectoryPoint& pt) {
    ++stamp_;
    if (stamp_ == 0) {  // wrapped: clear the marks once every 2^32 points
      std::fill(mark_.begin(), mark_.end(), 0);
      stamp_ = 1;
    }
    queue_.clear();
    best_ = Closest{};
    if (pt.triangle && *pt.triangle < surface_.mesh.num_faces()) seed(*pt.triangle, p);
    if (pt.a.allFinite() && pt.a.squaredNorm() > 0.0) {
      for (double sign : {1.0, -1.0}) {
        raycast::Ray ray;
        ray.origin = p;
        ray.direction = sign * pt.a;
        if (auto hit = surface_.bvh.first_hit(ray)) seed(hit->triangle, p);
      }
    }
    if (auto top = topmost_hit(surface_, p.x(), p.y())) seed(top->triangle, p);
    if (queue_.empty()) seed(0, p);  // nothing hit: walk from anywhere (slow, still exact
                                     // within face 0's connected component)
    for (std::size_t q = 0; q < queue_.size() && q < kMaxFacesPerPoint; ++q) {
      const auto [f, d] = queue_[q];
      // a face farther than the best distance plus its own size cannot lead, across its
      // edges, to a nearer face within reach
      if (d > best_.distance + size(f)) continue;
      for (std::int32_t g : surface_.topology.neighbour[f]) {
        if (g != surface::kNoFace) seed(static_cast<std::uint32_t>(g), p);
      }
    }
    return best_;
  }

 private:
  double size(std::uint32_t f) const {
    const Face& face = surface_.mesh.faces[f];
    const auto& v = surface_.mesh.vertices;
    return std::max({(v[face[1]] - v[face[0]]).norm(), (v[face[2]] - v[face[1]]).norm(),
                     (v[face[0]] - v[face[2]]).norm()});
  }

  void seed(std::uint32_t f, const Vec3& p) {
    if (mark_[f] == stamp_) return;
    mark_[f] = stamp_;
    const Face& face = surface_.mesh.faces[f];
    const auto& v = surface_.mesh.vertices;
    const Vec3 c = detail::closest_point_on_triangle(p, v[face[0]], v[face[1]], v[face[2]]);
    const double d = (c - p).norm();
    if (d < best_.distance) best_ = Closest{d, f, c};
    queue_.emplace_back(f, d);
  }

  const MeshSurface& surface_;
  std::vector<std::uint32_t> mark_;
  std::uint32_t stamp_ = 0;
  std::vector<std::pair<std::uint32_t, double>> queue_;
  Closest best_;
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
  summarise(report);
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
    const Closest c = nearest.find(pt.p, pt);
    report.distance.push_back(std::abs(c.distance - standoff));
    const Vec3 inward = -outward_normal(surface, c.triangle, c.point, orientation);
    report.angle_rad.push_back(angle_between_unit(pt.a, inward));
    if (accuracy) {
      const SurfaceAccuracy& acc = surface.accuracy;
      report.noise.push_back(interpolate_at(surface, c.triangle, c.point, acc.noise));
      report.position_sigma.push_back(interpolate_at(surface, c.triangle, c.point, acc.position_sigma));
      report.angle_sigma_rad.push_back(interpolate_at(surface, c.triangle, c.point, acc.angle_sigma_rad));
    }
  }
  summarise(report);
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
