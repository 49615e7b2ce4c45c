// How a surface model and a planned path compare with the exact scene they were measured
// from (scene/scene.hpp): what a rehearsal measures, and what the planner's own quality
// report (judged against the model it planned on) cannot say.
#pragma once

#include <span>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/trajectory.hpp"
#include "aimpath/scene/scene.hpp"

namespace aimpath::operation {

/// Distances to the analytic surface of a mesh's vertices (the measurement noise that
/// survived) and of its face centroids (plus the error of interpolating between
/// measurements), metres. Zero for an empty mesh.
struct MeshAccuracy {
  double vertex_rms = 0.0, vertex_max = 0.0;
  double centroid_rms = 0.0, centroid_max = 0.0;
};
MeshAccuracy mesh_accuracy(const scene::Scene& truth, const TriangleMesh& mesh);

/// A planned path against the exact scene.
struct PathAccuracy {
  std::vector<double> target_error;  // |A_i − the point aimed at|, metres, per target
  double distance_rms = 0.0, distance_max = 0.0;     // the points to the true surface, metres
  double angle_mean_deg = 0.0, angle_max_deg = 0.0;  // a against the true inward normal
};
/// aimed_V: the points the operator aimed at, in target order (extra ones are ignored).
PathAccuracy path_accuracy(const scene::Scene& truth, const path::Trajectory& trajectory,
                           std::span<const Vec3> aimed_V);

}  // namespace aimpath::operation
