// Synthetic scans of a Scene: a multibeam sonar (organized, beams × pings, with real
// occlusion holes behind the pipe) and a jittered top-down sampling (what a mosaic of many
// pings looks like). Seeded: the same spec gives the same cloud.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/scene/scene.hpp"

namespace aimpath::scene {

/// A multibeam sonar with a unidirectional scanning pattern (the paper's §6 simulation,
/// 32 × 32): a fan of `beams` across-track, swept through `pings` along-track tilts.
/// Beam direction in the sonar frame S (x forward, y left, z up, boresight −z) for
/// across-track angle α and tilt β: (cos α sin β, sin α, −cos α cos β).
struct SonarSpec {
  Iso3 X_VS = Iso3(Eigen::Translation3d(0.0, 0.0, -0.5));  // sonar pose on the vehicle
  std::size_t beams = 32;
  std::size_t pings = 32;
  double fan_deg = 60.0;        // total across-track aperture; α from −fan/2 to +fan/2
  double tilt_min_deg = 0.0;    // β of the first ping (positive tilts forward)
  double tilt_max_deg = 65.0;   // β of the last ping
  double max_range = 5.0;       // metres; no echo beyond → NaN
  double range_noise = 0.005;   // σ of the Gaussian range noise, metres
  double outlier_fraction = 0.0;  // returns replaced by a spurious echo in the water column
  std::uint64_t seed = 1;
};

/// A cloud with, per point, the part it was sampled from (kNone for a NaN return,
/// kOutlier for a spurious one).
struct LabelledCloud {
  PointCloud cloud;
  std::vector<SurfacePart> part;
};

/// Scans the scene: organized cloud, width = beams, height = pings (row = ping). Each
/// return is the exact first hit plus Gaussian range noise along the beam; an outlier is
/// put at a uniform 25–95 % of the true range. Throws InputError naming the SonarSpec
/// field when the spec is invalid (zero beams, non-positive range, fraction outside [0, 1]).
LabelledCloud scan_multibeam_labelled(const Scene& scene, const SonarSpec& spec = {});
PointCloud scan_multibeam(const Scene& scene, const SonarSpec& spec = {});

/// An axis-aligned rectangle in the (x, y) plane of V.
struct Region {
  double x_min = 0.2, x_max = 2.2;
  double y_min = -1.0, y_max = 1.0;
};

/// A disc in the (x, y) plane.
struct Disc {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0.0;
};

/// A jittered top-down sampling: one point per grid cell of `spacing`, moved uniformly
/// within the cell, at the upper surface height plus Gaussian noise σ in z. Outliers are
/// moved ±(0.1–0.5) m in z. Points inside `hole` are left out.
struct GridSampling {
  double spacing = 0.03;
  double noise = 0.005;
  double outlier_fraction = 0.0;
  std::uint64_t seed = 1;
  Region region;
  std::optional<Disc> hole;
};

/// Samples the scene as an unorganized cloud (height 1). Throws InputError naming the
/// GridSampling field when the spec is invalid or would give more than 10^7 points.
LabelledCloud sample_unorganized_labelled(const Scene& scene, const GridSampling& spec = {});
PointCloud sample_unorganized(const Scene& scene, const GridSampling& spec = {});

}  // namespace aimpath::scene
