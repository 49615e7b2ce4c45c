// The quality report the operator checks before the trajectory is sent: how far each tool
// point is from the surface model and how far its approach deviates from the normal.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/trajectory.hpp"

namespace aimpath::path {

struct QualityReport {
  std::vector<double> distance;   // per point, metres: |distance to the surface − standoff|
  std::vector<double> angle_rad;  // per point: angle between a and the inward surface normal
  // Over the points on the surface (bridge points, straight joins over a gap, apart):
  double max_distance = 0.0;
  double mean_distance = 0.0;
  double max_angle_deg = 0.0;
  double mean_angle_deg = 0.0;
  // Over the bridge points (TrajectoryPoint::bridge): how far the joins leave the surface.
  std::size_t bridge_points = 0;
  double bridge_max_distance = 0.0;   // metres
  double bridge_max_angle_deg = 0.0;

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

/// Against the scan as measured: the mesh's faces over its measured vertices
/// (MeshSurface::measured_vertices when it was smoothed, else mesh.vertices), so a path
/// planned on the smoothed model is judged against what the scan measured.
/// distance = |distance to the nearest triangle − standoff| (exact: best-first over the
/// BVH), angle = ∠(a, inward normal at the closest point): kFace the measured triangle's,
/// kSmooth/kSurface the model's normals there. With kSurface and estimated normals, also
/// the accuracy fields (above). Throws ProcessingError when the BVH holds no triangle.
QualityReport evaluate_quality(const MeshSurface& surface, const Trajectory& trajectory,
                               double standoff = 0.0,
                               Orientation orientation = Orientation::kFace);

}  // namespace aimpath::path
