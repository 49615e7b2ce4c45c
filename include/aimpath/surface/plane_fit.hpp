// Seabed plane from a point cloud (paper §3, Eq. (1)): seeded RANSAC for robustness, then
// least squares on the inliers. Everything is computed relative to the points' centroid,
// so georeferenced clouds 1e5-1e6 m from the origin fit as well as local ones.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::surface {

struct PlaneFitOptions {
  std::uint64_t seed = 1;  // RANSAC sampling; the same seed gives the same fit
  // RANSAC stops after max_iterations, or earlier once the best hypothesis so far would
  // have been found with probability `confidence` (adaptive; set confidence = 1 to run
  // every iteration). At least min_iterations are always drawn.
  std::size_t max_iterations = 1000;
  std::size_t min_iterations = 50;
  double confidence = 0.999;
  // Hypotheses are scored on this many randomly chosen points (all when fewer).
  std::size_t score_sample = 4000;

  // Inlier distance (metres). > 0: used as given. 0: from a robust noise estimate,
  // threshold_sigmas · sigma, where sigma comes from the least-median-of-squares
  // hypothesis (assumes more than half of the points lie on the plane), refined on its
  // inliers; never below min_inlier_threshold (noise-free input).
  double inlier_threshold = 0.0;
  double threshold_sigmas = 3.0;
  double min_inlier_threshold = 1e-6;
  // Least-squares refits on the inliers of the previous plane.
  std::size_t refine_iterations = 2;

  // Flatness verdict for the tool: flat = rms <= flat_rms && inlier fraction >=
  // flat_inlier_fraction (defaults: 1 cm, the tool's tolerance; 80 % of the points).
  double flat_rms = 0.01;
  double flat_inlier_fraction = 0.8;
};

struct PlaneFit {
  Plane plane;                    // Eq. (1): m·p = d, |m| = 1, d >= 0 (m from origin to plane)
  Vec3 centroid = Vec3::Zero();   // p_V, mean of the inliers projected onto the plane
  double rms = 0.0;               // RMS distance of the inliers to the plane (metres)
  double max_abs_residual = 0.0;  // largest |distance| over the inliers (metres)
  std::size_t inliers = 0;        // points within inlier_threshold of the final plane
  std::size_t points = 0;         // usable (finite) points
  double inlier_threshold = 0.0;  // metres, as given or estimated
  double noise_sigma = 0.0;       // point noise (m): the robust estimate, or the rms when the threshold is given
  bool flat = false;              // see PlaneFitOptions::flat_rms
  std::vector<double> residuals;  // signed m·p - d per measurement (DVL beams); empty for clouds

  double inlier_fraction() const { return points == 0 ? 0.0 : static_cast<double>(inliers) / static_cast<double>(points); }
};

/// Robust plane through the finite points of cloud (NaN grid places of an organized
/// cloud are skipped). Throws InputError naming the option when options are out of range,
/// ProcessingError when fewer than 3 finite points remain or they are all collinear
/// (or coincide).
PlaneFit fit_plane(const PointCloud& cloud, const PlaneFitOptions& options = {});

/// Plane with normal direction `normal` (any length but zero) through point p_V, in the
/// Eq. (1) convention: m flipped so that d >= 0; when the plane passes through the origin
/// (|d| <= 1e-12 · max(1, |p_V|)) d = 0 and m points down (m.z < 0; then m.y < 0, m.x < 0
/// for planes containing z). @pre normal finite and non-zero.
Plane oriented_plane(const Vec3& normal, const Vec3& p_V);

}  // namespace aimpath::surface
