#include "aimpath/path/targets.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::path {
namespace {

std::string name(std::size_t index) { return "target " + std::to_string(index + 1); }

std::string format(const Vec3& v) {
  std::ostringstream out;
  out.precision(9);
  out << '(' << v.x() << ", " << v.y() << ", " << v.z() << ')';
  return out.str();
}

void check_indication(const Indication& indication, std::size_t index) {
  if (!indication.origin_V.allFinite()) {
    throw InputError(name(index) + ": camera position is not finite: " +
                     format(indication.origin_V));
  }
  if (!indication.direction_V.allFinite()) {
    throw InputError(name(index) + ": ray direction is not finite: " +
                     format(indication.direction_V));
  }
  if (indication.direction_V.squaredNorm() == 0.0) {
    throw InputError(name(index) + ": ray direction is zero");
  }
}

}  // namespace

Indication to_vehicle_frame(const Iso3& X_VS, const Indication& indication_S) {
  return {X_VS * indication_S.origin_V, X_VS.linear() * indication_S.direction_V};
}

Vec3 pan_tilt_direction(double pan_rad, double tilt_rad) {
  return {std::cos(tilt_rad) * std::cos(pan_rad), std::cos(tilt_rad) * std::sin(pan_rad),
          -std::sin(tilt_rad)};
}

Vec3 pan_tilt_direction_deg(double pan_deg, double tilt_deg) {
  constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  return pan_tilt_direction(pan_deg * kRadPerDeg, tilt_deg * kRadPerDeg);
}

std::array<double, 2> pan_tilt_deg_towards(const Vec3& camera_V, const Vec3& p_V) {
  const Vec3 d = p_V - camera_V;
  return {std::atan2(d.y(), d.x()) * 180.0 / M_PI, std::atan2(-d.z(), std::hypot(d.x(), d.y())) * 180.0 / M_PI};
}

Indication indication_from_pan_tilt_deg(const Vec3& camera_V, double pan_deg, double tilt_deg) {
  return {camera_V, pan_tilt_direction_deg(pan_deg, tilt_deg)};
}

Vec3 target_on_plane(const Plane& plane, const Indication& indication, std::size_t index) {
  check_indication(indication, index);
  if (!plane.m.allFinite() || !std::isfinite(plane.d)) {
    throw InputError(name(index) + ": plane is not finite: m = " + format(plane.m) +
                     ", d = " + std::to_string(plane.d));
  }
  const Vec3& P = indication.origin_V;
  const Vec3& d = indication.direction_V;
  const double m_dot_d = plane.m.dot(d);  // Eq. 3 denominator
  if (!(std::abs(m_dot_d) >= kParallelTolerance * d.norm() * plane.m.norm())) {
    throw ProcessingError(name(index) + ": ray parallel to the plane (|m·d|/|d| = " +
                          std::to_string(std::abs(m_dot_d) / d.norm()) + ", below " +
                          std::to_string(kParallelTolerance) + ")");
  }
  const double t = -(plane.m.dot(P) - plane.d) / m_dot_d;  // Eq. 3
  if (t < 0.0) {
    throw ProcessingError(name(index) + ": the plane is behind the camera (t = " +
                          std::to_string(t) + ")");
  }
  return P + t * d;  // Eq. 5
}

std::vector<Vec3> targets_on_plane(const Plane& plane, std::span<const Indication> indications) {
  std::vector<Vec3> targets;
  targets.reserve(indications.size());
  for (std::size_t i = 0; i < indications.size(); ++i) {
    targets.push_back(target_on_plane(plane, indications[i], i));
  }
  return targets;
}

namespace {

raycast::Ray camera_ray(const Indication& indication) {
  raycast::Ray ray;
  ray.origin = indication.origin_V;
  ray.direction = indication.direction_V;
  ray.t_min = 0.0;
  return ray;
}

std::string miss_message(std::size_t index, const Indication& indication, const std::string& surface) {
  return name(index) + ": ray misses " + surface + " (camera at " + format(indication.origin_V) +
         ", direction " + format(indication.direction_V) + ")";
}

std::string extent(const MeshSurface& surface) {
  const Eigen::AlignedBox3d& b = surface.bounds;
  std::ostringstream out;
  out.precision(4);
  out << surface.mesh.num_faces() << " faces, x " << b.min().x() << ".." << b.max().x() << ", y "
      << b.min().y() << ".." << b.max().y() << ", z " << b.min().z() << ".." << b.max().z() << " m";
  return out.str();
}

}  // namespace

raycast::Hit target_on_mesh(const MeshSurface& surface, const Indication& indication,
                            std::size_t index) {
  check_indication(indication, index);
  const raycast::Ray ray = camera_ray(indication);
  if (std::optional<raycast::Hit> hit = surface.bvh.first_hit(ray)) return *hit;  // Eq. 6–13
  const raycast::Bvh* measured_bvh = surface.measured_bvh();
  if (!measured_bvh) {
    throw ProcessingError(miss_message(index, indication, "the mesh as measured (" + extent(surface) + ")"));
  }
  // Smoothing moved the vertices (a border may have drawn in): the ray's hit on the scan
  // as measured, carried to the same place (face and barycentrics) of the model.
  const std::optional<raycast::Hit> measured = measured_bvh->first_hit(ray);
  if (!measured) {
    throw ProcessingError(miss_message(index, indication,
                                       "both the smoothed model and the mesh as measured (" + extent(surface) + ")"));
  }
  raycast::Hit hit = *measured;
  const Face& f = surface.mesh.faces[hit.triangle];
  hit.point = hit.w() * surface.mesh.vertices[f[0]] + hit.u * surface.mesh.vertices[f[1]] +
              hit.v * surface.mesh.vertices[f[2]];
  hit.t = (hit.point - ray.origin).dot(ray.direction) / ray.direction.squaredNorm();
  return hit;
}

void require_targets_hit(const raycast::Bvh& measured, std::span<const Indication> indications,
                         const std::string& surface) {
  for (std::size_t i = 0; i < indications.size(); ++i) {
    check_indication(indications[i], i);
    if (!measured.first_hit(camera_ray(indications[i]))) {
      throw ProcessingError(miss_message(i, indications[i], surface));
    }
  }
}

std::optional<cloud::NormalRegion> transect_region(const raycast::Bvh& measured,
                                                   std::span<const Indication> indications) {
  cloud::NormalRegion region;
  region.half_width = kTransectRegionMargin;
  std::optional<Eigen::Vector2d> previous;
  for (const Indication& indication : indications) {
    const std::optional<raycast::Hit> hit = measured.first_hit(camera_ray(indication));
    if (!hit) return std::nullopt;
    const Eigen::Vector2d p = hit->point.head<2>();
    region.segments_xy.push_back({previous.value_or(p), p});
    previous = p;
  }
  if (region.segments_xy.empty()) return std::nullopt;
  return region;
}

std::vector<raycast::Hit> targets_on_mesh(const MeshSurface& surface,
                                          std::span<const Indication> indications) {
  std::vector<raycast::Hit> targets;
  targets.reserve(indications.size());
  for (std::size_t i = 0; i < indications.size(); ++i) {
    targets.push_back(target_on_mesh(surface, indications[i], i));
  }
  return targets;
}

}  // namespace aimpath::path
