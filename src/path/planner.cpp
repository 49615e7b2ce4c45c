#include "aimpath/path/planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/path/flat.hpp"
#include "aimpath/path/transect.hpp"

namespace aimpath::path {
namespace {

std::string format(const char* pattern, double a, double b) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, pattern, a, b);
  return buffer;
}

// "rms 3.1 mm <= 10.0 mm, inliers 97.0 % >= 80.0 %" with the comparisons as they came out.
std::string flatness_terms(const PlanRequest& request, const surface::PlaneFit& fit) {
  const double rms_mm = fit.rms * 1e3, limit_mm = request.flat_rms * 1e3;
  const double fraction = fit.inlier_fraction() * 100.0;
  const double limit_fraction = request.flat_inlier_fraction * 100.0;
  return format(fit.rms <= request.flat_rms ? "rms %.1f mm <= %.1f mm" : "rms %.1f mm > %.1f mm",
                rms_mm, limit_mm) +
         format(fit.inlier_fraction() >= request.flat_inlier_fraction ? ", inliers %.1f %% >= %.1f %%"
                                                                      : ", inliers %.1f %% < %.1f %%",
                fraction, limit_fraction);
}

void check_request(const PlanRequest& request) {
  if (request.indications.empty()) throw InputError("plan: no target indications given");
  if (!(request.step >= 0.0) || !std::isfinite(request.step)) {
    throw InputError("plan: step: expected a length >= 0 in metres, found " +
                     std::to_string(request.step));
  }
  if (!std::isfinite(request.standoff)) throw InputError("plan: standoff is not finite");
}

const Plane& require_plane(const PlanRequest& request, const char* mode) {
  if (!request.plane_fit) {
    throw InputError(std::string("plan: ") + mode + " mode needs the bottom plane (a plane fit)");
  }
  return request.plane_fit->plane;
}

const MeshSurface& require_mesh(const PlanRequest& request, const char* mode) {
  if (!request.mesh) throw InputError(std::string("plan: ") + mode + " mode needs a mesh surface");
  return *request.mesh;
}

// Targets on the plane, each within reach of the scan it was fitted to.
std::vector<Vec3> plane_targets(const PlanRequest& request, const Plane& plane,
                                std::span<const Indication> indications) {
  std::vector<Vec3> targets = targets_on_plane(plane, indications);
  if (!request.scan_bounds_V || request.scan_bounds_V->isEmpty()) return targets;
  const Eigen::AlignedBox3d& box = *request.scan_bounds_V;
  const double allowed = std::max(kMinOutsideScan, box.diagonal().norm());
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const double outside = box.exteriorDistance(targets[i]);
    if (outside > allowed) {
      char what[256];
      std::snprintf(what, sizeof what,
                    "target %zu: meets the fitted plane at (%.3f, %.3f, %.3f), %.3f m outside the scan "
                    "(at most %.3f m: the scan's size); the plane is not measured there",
                    i + 1, targets[i].x(), targets[i].y(), targets[i].z(), outside, allowed);
      throw ProcessingError(what);
    }
  }
  return targets;
}

std::vector<Vec3> hit_points(const std::vector<raycast::Hit>& hits) {
  std::vector<Vec3> points;
  points.reserve(hits.size());
  for (const auto& h : hits) points.push_back(h.point);
  return points;
}

std::string skipped_warning(const std::vector<SkippedSample>& skipped) {
  std::string text = "template: " + std::to_string(skipped.size()) +
                     " point(s) found no surface below them and were left out:";
  constexpr std::size_t kListed = 20;  // enough to locate the problem; the rest are counted
  for (std::size_t i = 0; i < skipped.size() && i < kListed; ++i) {
    text += (i == 0 ? " " : ", ") + std::string("segment ") +
            std::to_string(skipped[i].segment + 1) + " point " + std::to_string(skipped[i].index);
  }
  if (skipped.size() > kListed) text += ", …";
  return text;
}

}  // namespace

std::string to_string(PlanMode mode) {
  switch (mode) {
    case PlanMode::kFlat: return "flat";
    case PlanMode::kTransect: return "transect";
    case PlanMode::kTemplate: return "template";
    case PlanMode::kAuto: return "auto";
  }
  return "unknown";
}

std::optional<PlanMode> plan_mode_from_string(std::string_view text) {
  if (text == "flat") return PlanMode::kFlat;
  if (text == "transect") return PlanMode::kTransect;
  if (text == "template") return PlanMode::kTemplate;
  if (text == "auto") return PlanMode::kAuto;
  return std::nullopt;
}

PlanResult plan(const PlanRequest& request) {
  check_request(request);
  PlanResult result;
  PlanMode mode = request.mode;
  result.reason = "requested";
  if (mode == PlanMode::kAuto) {
    if (!request.plane_fit) {
      require_mesh(request, "auto (without a plane fit, the transect)");
      mode = PlanMode::kTransect;
      result.reason = "no plane fit given: transect on the mesh";
    } else if (request.plane_fit->flat) {
      mode = PlanMode::kFlat;
      result.reason = "plane fit flat: " + flatness_terms(request, *request.plane_fit);
    } else {
      mode = PlanMode::kTransect;
      result.reason = "not flat: " + flatness_terms(request, *request.plane_fit);
      if (!request.mesh) {
        throw InputError("plan: auto: the bottom is " + result.reason +
                         ", and the transect it needs has no mesh surface");
      }
    }
  }
  const std::span<const Indication> indications(request.indications);
  switch (mode) {
    case PlanMode::kFlat: {
      const Plane& plane = require_plane(request, "flat");
      const auto targets = plane_targets(request, plane, indications);
      FlatOptions options;
      options.step = request.step;
      result.trajectory = plan_flat(plane, targets, options);
      result.mode = Mode::kFlat;
      break;
    }
    case PlanMode::kTransect: {
      const MeshSurface& mesh = require_mesh(request, "transect");
      const auto hits = targets_on_mesh(mesh, indications);
      TransectOptions options;
      options.orientation = request.orientation;
      options.bridge_gaps = request.bridge_gaps;
      result.trajectory = plan_transect(mesh, std::span<const raycast::Hit>(hits), options);
      result.mode = Mode::kTransect;
      result.on_mesh = true;
      break;
    }
    case PlanMode::kTemplate: {
      TemplateOptions options;
      options.step = request.step > 0.0 ? request.step : kDefaultTemplateStep;
      options.length = request.template_length;
      options.orientation = request.orientation;
      options.skip_off_surface = request.skip_off_surface;
      TemplatePlan planned;
      if (request.mesh) {
        const auto targets = hit_points(targets_on_mesh(*request.mesh, indications));
        planned = plan_template(*request.mesh, targets, request.template_curve, options);
        result.on_mesh = true;
      } else {
        const Plane& plane = require_plane(request, "template");
        const auto targets = plane_targets(request, plane, indications);
        planned = plan_template(plane, targets, request.template_curve, options);
      }
      result.trajectory = std::move(planned.trajectory);
      result.skipped = std::move(planned.skipped);
      if (!result.skipped.empty()) result.warnings.push_back(skipped_warning(result.skipped));
      result.mode = Mode::kTemplate;
      break;
    }
    case PlanMode::kAuto: break;  // resolved above
  }
  if (request.standoff != 0.0) apply_standoff(result.trajectory, request.standoff);
  if (result.on_mesh) {
    result.quality =
        evaluate_quality(*request.mesh, result.trajectory, request.standoff, request.orientation);
    for (auto& w : accuracy_warnings(*request.mesh, result.quality)) result.warnings.push_back(std::move(w));
  } else {
    result.quality = evaluate_quality(request.plane_fit->plane, result.trajectory, request.standoff);
  }
  return result;
}

}  // namespace aimpath::path
