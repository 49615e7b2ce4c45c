// Surface normals of a point set at the tool's scale: a robust, weighted plane
// fit (PCA) over a radius around every point, oriented to the sensor side, with the local
// noise, the position and the approach-axis uncertainty that the fit implies, and an
// optional local quadratic fit (moving least squares) that moves each point onto the
// fitted surface. The paper (§4) takes the tool's approach from the triangle under it
// (a = −n of Eq. 13's face); on a noisy scan that normal is the noise's, so the planner's
// `surface` orientation uses these normals instead.
//
// The fit at a point q with neighbours p_j, |p_j − q| <= r:
//   spatial weight   w_j = 1 − |p_j − q|² / r²                      (Epanechnikov)
//   plane            the weighted centroid c and the eigenvector of the least eigenvalue
//                    of Σ w_j (p_j − c)(p_j − c)ᵀ (weighted PCA)
//   robust weights   re-fitted 3 times with w_j · ψ(e_j), ψ Tukey's biweight of the
//                    residual e_j = n·(p_j − c) at 4.685 s, s = 1.4826 · median|e| the
//                    first time, then the weighted RMS residual / 0.910 (outliers and the
//                    far side of an edge get weight 0)
//   edges            a point whose fit leaves residuals well above the scan's noise
//                    (σ_q > crease_ratio · max(σ_scan, 0.02 r): an edge or a corner in the
//                    neighbourhood) is fitted again with only the neighbours whose own
//                    normal is within crease_angle of its side's: the plane of the
//                    well-fitted neighbour that its 8 nearest neighbours lie closest to.
//                    The neighbourhood shrinks to the point's own side of the edge.
//   noise            σ_q = sqrt(Σ w e² / Σ w · n_eff / (n_eff − 3)) / 0.910, n_eff = (Σw)²/Σw²
//                    (0.910: the RMS of Tukey-weighted Gaussian residuals, per σ)
//   approach 1σ      sqrt(σ_q² Σw²u²/(Σwu²)² + σ_q² Σw²v²/(Σwv²)²), (u, v) in-plane
//   position 1σ      σ_q for a point not smoothed; for a smoothed one the 1σ of the
//                    quadratic's value at q (from the weighted least-squares covariance).
//   smoothing        likewise at the seeds: each seed fits its quadratic (in its own
//                    frame, over the smoothing radius) and every point blends the seeds'
//                    quadratics within 0.75 r evaluated at itself (the offset along each
//                    seed's normal and its variance, the normals' weights); a point at an
//                    edge, with fewer than 3 such seeds or a seed whose normal is more than
//                    6.5° from its own, and every point when the smoothing radius is below
//                    r or with every_point, is projected onto a quadratic of its own.
//   seeds            the fits above are made at seeds, one point per cube of edge r/2
//                    that holds any; every other point blends the fits of the seeds within
//                    0.75 r (weights (1 − d²/(0.75 r)²)², the normals normalized, the
//                    statistics averaged). Neighbouring points' fits share most of their
//                    neighbours, so the blend loses nothing measurable; a point with fewer
//                    than 3 seeds, a seed at an edge (σ above the edge test's), or a seed
//                    whose normal is further from the blend than 3 of its own approach 1σ
//                    (clamped to 5°–6.5°) is fitted itself. NormalOptions::every_point fits
//                    every point.
// Automatic radius: the predicted RMS approach error of that fit is about
// 1.95 σ / (r² √ρ) for noise σ and point density ρ (points per m²), so
//   r = max(min_radius, sqrt(1.95 σ / (θ √ρ)), sqrt(3 · min_neighbours / (π ρ)))
// capped at max_radius, with θ = target_angle_deg, σ and ρ measured by a pilot fit.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "aimpath/cloud/knn.hpp"
#include "aimpath/core/types.hpp"

namespace aimpath::cloud {

/// The tool footprint radius assumed when none is given, metres (a 5 cm sampler/brush).
inline constexpr double kDefaultToolRadius = 0.025;

/// NormalOptions::smooth_radius: smooth over the normal fit radius.
inline constexpr double kSmoothAtNormalRadius = -1.0;

/// The scan's noise that decides the edge test (σ above crease_ratio times it) is the
/// median σ_q of the seeds' fits, of every stride-th seed in the seeds' order when there
/// are more than this many (stride the least that leaves at most this many): a sample
/// that does not depend on NormalOptions::region.
inline constexpr std::size_t kNoiseSampleSeeds = 20000;

/// Where the normals are wanted (NormalOptions::region): the points whose horizontal
/// distance (in x, y) to one of the segments is at most half_width (a strip along a
/// path; a segment whose ends are equal is a disc).
struct NormalRegion {
  std::vector<std::array<Eigen::Vector2d, 2>> segments_xy;
  double half_width = 0.0;  // metres

  /// The horizontal distance from p_V to the nearest segment (inf without segments).
  double distance_xy(const Vec3& p_V) const;
  bool contains(const Vec3& p_V) const { return distance_xy(p_V) <= half_width; }
};

struct NormalOptions {
  /// Fit radius, metres; 0 = automatic (above). An explicit radius is used as given.
  double radius = 0.0;
  /// The tool's footprint radius: the automatic radius never goes below it.
  double min_radius = kDefaultToolRadius;
  /// The automatic radius never goes above this (metres; 0 = 4 × min_radius, or the radius
  /// holding 3 × min_neighbours points if larger): wider, it is no longer the tool's surface.
  double max_radius = 0.0;
  /// The automatic radius aims at this predicted RMS approach error, degrees.
  double target_angle_deg = 2.0;
  /// > 0: fit a local quadratic over this radius (metres) and move each point onto it;
  /// kSmoothAtNormalRadius (< 0): over the normal fit radius; 0: no smoothing.
  double smooth_radius = 0.0;
  /// Normals point towards this point (the sensor); nullopt: towards +z (a sensor above).
  /// A reference normal per point (the `reference` argument) takes precedence.
  std::optional<Vec3> p_V_viewpoint;
  /// Fewer neighbours than this within the radius: the nearest min_neighbours are used.
  std::size_t min_neighbours = 10;
  double crease_ratio = 1.5;      // edge test (above)
  double crease_angle_deg = 25.0; // normal-difference rejection at an edge
  unsigned threads = 2;           // worker threads (1 = this thread only)
  /// Fit at every point rather than at seeds r/2 apart blended between (above): slower
  /// (every point is a full robust fit), for reference.
  bool every_point = false;
  /// Estimate only at the points in this region. Every fit still draws on the whole
  /// cloud, and the fits a point's result depends on (its seeds, its neighbours' normals
  /// at an edge, the quadratics it blends: within 2r + smooth radius + 0.75 r) are made
  /// wherever they lie, so a point in the region gets the same result, bit for bit, as
  /// with no region (unless a neighbourhood so sparse that it took min_neighbours points
  /// from beyond the radius reaches past them). A point outside gets a NaN normal, its
  /// input position and zero statistics, as if not estimated.
  std::optional<NormalRegion> region;
};

/// What the automatic radius was chosen from.
struct RadiusChoice {
  double radius = 0.0;    // metres, the one used
  double needed = 0.0;    // metres the noise and density ask for (may exceed max_radius)
  double spacing = 0.0;   // metres, 1/√ρ from the pilot fit's neighbour counts
  double noise = 0.0;     // metres, median σ_q of the pilot fit
};

/// Per point of the input cloud (same index; a non-finite input point gets NaN normal
/// and position and zero counts).
struct PointNormals {
  std::vector<Vec3> normal;            // unit, sensor side
  std::vector<Vec3> position;          // on the fitted surface when smoothed, else the input
  std::vector<double> noise;           // σ_q, metres
  std::vector<double> position_sigma;  // metres, 1σ
  std::vector<double> angle_sigma_rad; // 1σ of the approach axis
  std::vector<std::uint32_t> neighbours;  // points with non-zero weight in the final fit
  std::vector<std::uint8_t> edge;      // 1: refitted at an edge (normal-difference rejection)
  double radius = 0.0;                 // metres, the fit radius used
  double smooth_radius = 0.0;          // metres used, 0 = not smoothed
  /// The scan's noise the edge test was made with (kNoiseSampleSeeds; the median σ_q of
  /// every fit when fitting every point), metres; the same with or without a region.
  double scan_noise = 0.0;
  RadiusChoice choice;                 // radius == choice.radius when it was automatic
  bool automatic_radius = false;
};

/// Chooses the fit radius for cloud's finite points (above); index is built over cloud.
/// Throws ProcessingError with fewer than 3 finite points; InputError for a bad option.
RadiusChoice choose_normal_radius(const PointCloud& cloud, const KnnIndex& index,
                                  const NormalOptions& options = {});

/// Normals of every finite point of cloud. `reference`, when not empty, must hold one
/// vector per point: each normal is turned to its side (e.g. a mesh's oriented vertex
/// normals). Throws ProcessingError with fewer than 3 finite points; InputError for a bad
/// option or a reference of the wrong size.
PointNormals estimate_normals(const PointCloud& cloud, const NormalOptions& options = {},
                              std::span<const Vec3> reference = {});
/// As above with an index already built over cloud.
PointNormals estimate_normals(const PointCloud& cloud, const KnnIndex& index,
                              const NormalOptions& options = {},
                              std::span<const Vec3> reference = {});

}  // namespace aimpath::cloud
