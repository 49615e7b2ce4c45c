#include "aimpath/operation/documents.hpp"

#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "aimpath/arm/joints_io.hpp"
#include "aimpath/arm/place.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "aimpath/path/trajectory_svg.hpp"

namespace aimpath::operation {

std::string trajectory_json(const Plan& plan) {
  std::string json = path::trajectory_to_json(plan.document);
  if (!plan.result || !plan.result->quality.has_accuracy) return json;
  const path::PlanRequest& request = *plan.request;
  const path::QualityReport& q = plan.result->quality;
  // The accuracy figures belong to the plan's report, not to the trajectory format
  // proper: they are added under quality.accuracy.
  nlohmann::ordered_json doc = nlohmann::ordered_json::parse(json);
  const path::SurfaceAccuracy& acc = request.mesh->accuracy;
  nlohmann::ordered_json a;
  a["orientation"] = path::to_string(request.orientation);
  a["normal_radius_m"] = acc.radius;
  a["normal_radius_automatic"] = acc.automatic_radius;
  a["needed_radius_m"] = acc.needed_radius;
  a["smooth_radius_m"] = acc.smooth_radius;
  a["tool_radius_m"] = acc.tool_radius;
  a["spacing_m"] = acc.spacing;
  a["scan_noise_m"] = acc.noise_median;
  a["edge_vertices"] = acc.edge_vertices;
  a["noise_median_m"] = q.noise_median;
  a["position_sigma_rms_m"] = q.position_sigma_rms;
  a["position_sigma_max_m"] = q.position_sigma_max;
  a["angle_sigma_rms_deg"] = q.angle_sigma_rms_deg;
  a["angle_sigma_max_deg"] = q.angle_sigma_max_deg;
  a["noise_m"] = q.noise;
  a["position_sigma_m"] = q.position_sigma;
  a["angle_sigma_rad"] = q.angle_sigma_rad;
  doc["quality"]["accuracy"] = a;
  return doc.dump(1) + "\n";
}

std::string trajectory_csv(const Plan& plan) { return path::trajectory_to_csv(plan.document.trajectory); }

namespace {

path::SvgOptions svg_options(const std::string& title, const Reach* reach) {
  path::SvgOptions svg;
  svg.title = title;
  if (reach) {
    path::SvgReach colours;
    colours.arm = reach->model ? reach->model->name : std::string("the arm");
    for (const arm::ReachPoint& p : reach->report.points) colours.reachable.push_back(p.reachable);
    svg.reach = std::move(colours);
  }
  return svg;
}

}  // namespace

std::string trajectory_svg(const Plan& plan, const std::string& title, const Reach* reach) {
  const path::SvgOptions svg = svg_options(title, reach);
  if (!plan.request || !plan.result) return path::trajectory_svg(plan.document.trajectory, svg);
  const path::PlanRequest& request = *plan.request;
  const path::PlanResult& result = *plan.result;
  return result.on_mesh ? path::trajectory_svg(result.trajectory, *request.mesh, svg)
                        : path::trajectory_svg(result.trajectory, request.plane_fit->plane, svg);
}

std::string quality_summary(const path::PlanResult& result) {
  const path::QualityReport& q = result.quality;
  const std::size_t n = result.trajectory.points.size();
  char line[320];
  // Against the scan as measured (path/quality.hpp); bridges leave it by design: apart.
  std::snprintf(line, sizeof line,
                "quality: %zu points, distance to the %s max %.1f mm mean %.1f mm, angle to the normal "
                "max %.1f deg mean %.1f deg",
                n, result.on_mesh ? "scan" : "plane", q.max_distance * 1e3,
                q.mean_distance * 1e3, q.max_angle_deg, q.mean_angle_deg);
  std::string out = line;
  if (q.bridge_points > 0) {
    std::snprintf(line, sizeof line, "; %zu bridge points (not in those figures) up to %.1f mm off the scan", q.bridge_points,
                  q.bridge_max_distance * 1e3);
    out += line;
  }
  return out;
}

std::string accuracy_summary(const path::PlanRequest& request, const path::PlanResult& result) {
  const path::SurfaceAccuracy& acc = request.mesh->accuracy;
  const path::QualityReport& q = result.quality;
  char line[400];
  std::snprintf(line, sizeof line,
                "accuracy: scan noise %.1f mm, spacing %.1f mm, normal radius %.1f cm (%s), %s; "
                "expect position %.1f mm RMS (max %.1f), approach %.1f deg RMS (max %.1f)",
                q.noise_median * 1e3, acc.spacing * 1e3, acc.radius * 1e2,
                acc.automatic_radius ? "automatic" : "given",
                acc.smooth_radius > 0.0 ? "smoothed" : "not smoothed", q.position_sigma_rms * 1e3,
                q.position_sigma_max * 1e3, q.angle_sigma_rms_deg, q.angle_sigma_max_deg);
  return line;
}

std::string noise_free_summary(const path::MeshSurface& surface) {
  char line[200];
  std::snprintf(line, sizeof line,
                "surface: no measurable noise (vertices %.1e of an edge off their faces' planes): used as "
                "measured, the approach from its faces, edges kept sharp",
                surface.accuracy.flatness);
  return line;
}

std::string timed_json(const motion::TimedTrajectory& timed) { return motion::timed_to_json(timed); }

std::string timed_csv(const motion::TimedTrajectory& timed) { return motion::timed_to_csv(timed); }

std::string joints_json(const Joints& joints) {
  return arm::joints_to_json(*joints.model, joints.X_VB, joints.joints, joints.slow_down_factor,
                             joints.timed.timing.speed);
}

std::string joints_csv(const Joints& joints) { return arm::joints_to_csv(joints.joints); }

std::string reach_json(const Reach& reach) {
  return arm::reach_to_json(*reach.model, reach.X_VB, reach.report, reach.place ? &*reach.place : nullptr);
}

std::string reach_csv(const Reach& reach) { return arm::reach_to_csv(reach.report); }

}  // namespace aimpath::operation

namespace aimpath::operation {

std::string moved_trajectory_json(const Plan& plan, const Iso3& X_VVm) {
  path::TrajectoryDocument doc = plan.document;
  doc.trajectory = arm::moved_trajectory(plan.document.trajectory, X_VVm);
  if (doc.surface.kind == path::SurfaceRecord::Kind::kPlane) {
    // m·p = d in V, p = X_VVm·p': (Rᵀm)·p' = d − m·t.
    const Vec3 m = X_VVm.linear().transpose() * doc.surface.plane.m;
    const double d = doc.surface.plane.d - doc.surface.plane.m.dot(X_VVm.translation());
    doc.surface.plane.m = d < 0.0 ? Vec3(-m) : m;
    doc.surface.plane.d = std::abs(d);
  }
  const Vec3 t = X_VVm.translation();
  const double yaw = std::atan2(X_VVm.linear()(1, 0), X_VVm.linear()(0, 0)) * 180.0 / M_PI;
  char line[200];
  std::snprintf(line, sizeof line, "as seen from the vehicle moved by x %+.3f m, y %+.3f m, z %+.3f m, yaw %+.1f deg",
                t.x(), t.y(), t.z(), yaw);
  std::string warning = line;
  if (doc.surface.kind == path::SurfaceRecord::Kind::kMesh && !doc.surface.file.empty())
    warning += "; " + doc.surface.file + " is in the vehicle frame before the move";
  doc.warnings.push_back(warning);
  return path::trajectory_to_json(doc);
}

}  // namespace aimpath::operation
