// The planner's front door: one request (indications + surface + options) in, one
// trajectory with its quality report out, whichever mode (paper §3 flat, §4 transect,
// §5 template) is asked for or, with kAuto, chosen from the plane fit's flatness verdict.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "aimpath/path/quality.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/targets.hpp"
#include "aimpath/path/template_curve.hpp"
#include "aimpath/path/trajectory.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace aimpath::path {

enum class PlanMode { kFlat, kTransect, kTemplate, kAuto };

/// "flat", "transect", "template", "auto" and back (nullopt for any other text).
std::string to_string(PlanMode mode);
std::optional<PlanMode> plan_mode_from_string(std::string_view text);

struct PlanRequest {
  PlanMode mode = PlanMode::kAuto;
  std::vector<Indication> indications;  // camera rays, in the order the operator gave them
  // The fitted bottom plane: the flat mode's surface, the template's when there is no
  // mesh, and (its `flat` verdict) what kAuto decides by.
  std::optional<surface::PlaneFit> plane_fit;
  std::shared_ptr<const MeshSurface> mesh;  // transect; template (preferred to the plane)
  // Flatness thresholds the fit was made with (PlaneFitOptions), quoted in the reason.
  double flat_rms = surface::PlaneFitOptions{}.flat_rms;
  double flat_inlier_fraction = surface::PlaneFitOptions{}.flat_inlier_fraction;
  // Metres between points: flat, 0 = the targets only; template, the step g (0 = 0.01 m).
  double step = 0.0;
  // kSurface: scan normals at the tool's scale; kFace is the paper's (§4).
  Orientation orientation = Orientation::kSurface;
  double standoff = 0.0;     // tool held this far off the surface along −a, metres
  bool bridge_gaps = false;  // transect: join interruptions with straight bridges
  TemplateCurve template_curve;  // template mode: an expression or points
  std::optional<double> template_length;  // default |A_1A_2|
  bool skip_off_surface = false;          // template: leave out samples off the mesh
  // The scan's bounding box in V (the points measured). When given, a target on the fitted
  // plane (flat, template without a mesh) farther outside it than kMaxOutsideScan allows is
  // refused: the plane is an extrapolation there (a ray nearly parallel to the bottom).
  std::optional<Eigen::AlignedBox3d> scan_bounds_V;
};

/// How far outside the scan's bounding box a target on the fitted plane may lie: the box's
/// diagonal, and at least this many metres.
inline constexpr double kMinOutsideScan = 1.0;

struct PlanResult {
  Trajectory trajectory;  // after the standoff
  QualityReport quality;  // against the surface the mode planned on, with the standoff
  Mode mode = Mode::kFlat;  // the mode that ran
  bool on_mesh = false;     // planned (and judged) on the mesh, else on the plane
  std::string reason;       // why this mode ("requested", "plane fit flat: rms 3.1 mm <= …")
  std::vector<std::string> warnings;   // one line each (skipped template points, a scan
                                       // too noisy for the tool (accuracy_warnings), …)
  std::vector<SkippedSample> skipped;  // template samples left out (skip_off_surface)
};

/// Default template step when PlanRequest::step is 0, metres.
inline constexpr double kDefaultTemplateStep = 0.01;

/// Plans the request. kAuto: flat when plane_fit says flat, else transect. Targets come
/// from the indications on the surface the mode uses (Eq. 5 on the plane, Eq. 13 on the
/// mesh). Throws ProcessingError for a target on the plane too far outside scan_bounds_V
/// (named, with its distance); InputError for a missing surface the mode needs, no indications, a negative
/// or non-finite step/standoff, or bad template input; ProcessingError as the modes do
/// (a ray that misses, a gap, a template point off the mesh), naming the item.
PlanResult plan(const PlanRequest& request);

}  // namespace aimpath::path
