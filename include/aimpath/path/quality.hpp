// The quality report the operator checks before the trajectory is sent: how far each tool
// point is from the surface model and how far its approach deviates from the normal.
#pragma once

#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

struct QualityReport {
  std::vector<double> distance;   // per point, metres: |distance to the surface − standoff|
  std::vector<double> angle_rad;  // per point: angle between a and the inward surface normal
  double max_distance = 0.0;
  double mean_distance = 0.0;
  double max_angle_deg = 0.0;
  double mean_angle_deg = 0.0;

  // The accuracy the scan allows, filled on a mesh with estimated normals and
  // Orientation::kSurface; else empty and zero. Per point, interpolated from the vertices.
  std::vector<double> noise;            // local noise σ of the scan, metres
  std::vector<double> position_sigma;   // 1σ of the surface position, metres
  std::vector<double> angle_sigma_rad;  // 1σ of the approach axis
  bool has_accuracy = false;
  double noise_median = 0.0;            // metres
  double position_sigma_rms = 0.0;      // metres: the RMS position error to expect
  double position_sigma_max = 0.0;
  double angle_sigma_rms_deg = 0.0;     // the RMS approach error to expect
  double angle_sigma_max_deg = 0.0;
};

/// Thresholds of accuracy_warnings: the goal for the median approach error (the one
/// tests/path/noisy_surface_test.cpp holds the default planning to).
inline constexpr double kAccuracyWarnAngleDeg = 3.0;

/// Warnings (one line each) when the scan is too noisy or too sparse for the tool:
/// the automatic normal radius was capped below what the noise needs; the expected RMS
/// approach error exceeds kAccuracyWarnAngleDeg; the points are farther apart than the
/// tool footprint's diameter (the tool can sit between them) on a scan with measurable
/// noise (an exact mesh is its faces). Empty without accuracy (report.has_accuracy false).
std::vector<std::string> accuracy_warnings(const MeshSurface& surface, const QualityReport& report);

/// Against the plane m·p = d: distance = |m·p − d + standoff| (a tool held standoff metres
/// off the surface, on the vehicle side, scores 0); angle = ∠(a, m). Empty trajectory:
/// empty report with zero summaries. Throws InputError for a non-finite standoff.
QualityReport evaluate_quality(const Plane& plane, const Trajectory& trajectory,
                               double standoff = 0.0);

/// Against the mesh: distance = |distance to the nearest triangle − standoff|, angle =
/// ∠(a, −outward normal of that triangle at the closest point, per `orientation`).
/// The nearest triangle is found by a local search, not a scan of every face: seeds are
/// the point's own triangle, the first hits of the rays along ±a and the vertical ray at
/// (x, y); from them a walk over adjacency visits faces while they come within the best
/// distance found plus their size. Exact on a connected neighbourhood of the seeds.
/// With kSurface and estimated normals, also the accuracy fields (above).
QualityReport evaluate_quality(const MeshSurface& surface, const Trajectory& trajectory,
                               double standoff = 0.0,
                               Orientation orientation = Orientation::kFace);

}  // namespace aimpath::path
