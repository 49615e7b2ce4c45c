// Normals at the tool's scale (the method: normals.hpp): the automatic radius from a pilot
// fit, the robust fits at seeds (normals_fit.hpp, neighbourhoods from normals_grid.hpp) and
// the blend between them, the edge refits, and the optional projection onto a local
// quadratic (normals_quadratic.hpp).
#include "aimpath/cloud/normals.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <ranges>
#include <string>
#include <thread>
#include <utility>

#include "aimpath/core/error.hpp"
#include "aimpath/core/huge_pages.hpp"
#include "aimpath/core/parallel_for.hpp"
#include "normals_fit.hpp"
#include "normals_grid.hpp"
#include "normals_quadratic.hpp"

namespace aimpath::cloud {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Predicted RMS approach error = kAngleFactor · σ / (r² √ρ) for the Epanechnikov weight
// (see the header; from the weighted least-squares slope variance over a uniform disc).
constexpr double kAngleFactor = 1.95;
constexpr std::size_t kPilotSamples = 2000;
constexpr int kPilotRounds = 4;
constexpr std::size_t kPilotChunk = 128;  // the pilot's work items: few points, dear fits
// The automatic radius stays within this many tool footprint radii (unless the minimum
// neighbourhood is wider): a fit far wider than the tool is not the surface under it.
constexpr double kCapFactor = 4.0;
constexpr std::size_t kChunk = 1024;  // points per work item between the threads
// Seeds: one per sub-cube of edge r / kSeedsPerRadius; a point blends the seeds within
// kBlendRadius · r (about 7 on a surface sampled finely) when it has kMinBlendSeeds.
constexpr int kSeedsPerRadius = 2;
constexpr double kBlendRadius = 0.75;
constexpr std::size_t kMinBlendSeeds = 3;
// A seed whose normal is further from a point's blend than this many of its own approach
// 1σ (angle_sigma, the RMS of its about Rayleigh-distributed angle error: beyond 3σ chance
// explains a disagreement with odds of e⁻⁹), clamped to [kBlendAgreementDeg,
// kBlendAgreementMaxDeg], is not blended and the point is fitted itself: an edge, a bend
// too sharp for the blend (a 15 cm pipe's flank), or noise too large for the radius.
// Below 5° many points of a noisy scan at the default radius get fits of their own, each
// noisier than the blend it replaces; above ~6.5° the blend lags the bend of a pipe's
// flank.
constexpr double kBlendAgreementSigmas = 3.0;
constexpr double kBlendAgreementDeg = 5.0;
constexpr double kBlendAgreementMaxDeg = 6.5;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Nearest neighbours whose distances to a candidate plane decide an edge point's side.
constexpr std::size_t kSideProbe = 8;

// The large arrays of a 10⁶-point run (~150 MB) are reserved on transparent huge pages
// (reserve_huge, core/huge_pages.hpp): they are written once, and fewer, larger pages
// fault far less often.

void check_options(const NormalOptions& o) {
  const auto bad = [](double v) { return !(v >= 0.0) || !std::isfinite(v); };
  if (bad(o.radius)) throw InputError("normals: radius must be a length >= 0 in metres");
  if (bad(o.min_radius)) throw InputError("normals: min_radius must be a length >= 0 in metres");
  if (bad(o.max_radius)) throw InputError("normals: max_radius must be a length >= 0 in metres");
  if (!std::isfinite(o.smooth_radius))
    throw InputError("normals: smooth_radius must be a length in metres (< 0: the normal radius)");
  if (!(o.target_angle_deg > 0.0) || !std::isfinite(o.target_angle_deg))
    throw InputError("normals: target_angle_deg must be > 0");
  if (o.min_neighbours < 3) throw InputError("normals: min_neighbours must be at least 3");
  if (!(o.crease_ratio > 0.0) || !(o.crease_angle_deg > 0.0))
    throw InputError("normals: crease_ratio and crease_angle_deg must be > 0");
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Runs body(i) for i in [0, n) on `threads` threads (0 counts as 1), in chunks. body must
// not throw.
template <class Body>
void parallel_for(std::size_t n, unsigned threads, const Body& body, std::size_t chunk = kChunk) {
  aimpath::parallel_for(n, std::max(1u, threads), chunk, body);
}

}  // namespace

double NormalRegion::distance_xy(const Vec3& p_V) const {
  const Eigen::Vector2d p = p_V.head<2>();
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [a, b] : segments_xy) {
    const Eigen::Vector2d ab = b - a;
    const double length_sq = ab.squaredNorm();
    const double t = length_sq > 0.0 ? std::clamp((p - a).dot(ab) / length_sq, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (a + t * ab)).norm());
  }
  return best;
}

RadiusChoice choose_normal_radius(const PointCloud& cloud, const KnnIndex& index,
                                  const NormalOptions& options) {
  check_options(options);
  const std::size_t n = index.size();
  if (n < 3) {
    throw ProcessingError("normals: " + std::to_string(n) + " finite point(s), at least 3 needed");
  }
  const auto& points = cloud.points;  // neighbours are cloud indices
  // Pilot: neighbours of a seeded sample at 4 median nearest-neighbour distances (~20
  // points), or the tool footprint if larger.
  std::vector<std::size_t> sample(std::min(n, kPilotSamples));  // cloud indices
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  for (std::size_t k = 0; k < sample.size(); ++k) {
    sample[k] = index.cloud_index(n <= kPilotSamples ? k : pick(rng));
  }
  // (the sample's queries on the worker threads, each into its own place: the medians are
  // the same whatever the threads)
  const auto finite_only = [](std::vector<double>& v) { std::erase_if(v, [](double x) { return std::isnan(x); }); };
  std::vector<double> nn(sample.size(), kNaN);
  parallel_for(sample.size(), options.threads, [&](std::size_t k) {
    thread_local std::vector<Neighbour> nbrs;
    index.knn(points[sample[k]], 2, nbrs);
    if (nbrs.size() == 2) nn[k] = std::sqrt(nbrs[1].distance_sq);
  }, kPilotChunk);
  finite_only(nn);
  const double nn_median = std::max(median(nn), 1e-9);
  // Noise comparable to the radius is cut off by the ball (and the density with it): the
  // pilot radius grows until it holds ±3σ of the noise (at most kPilotRounds times).
  double r0 = std::max(options.min_radius, 4.0 * nn_median);
  std::vector<double> density, noise;
  for (int round = 0; round < kPilotRounds; ++round) {
    density.assign(sample.size(), 0.0);
    noise.assign(sample.size(), kNaN);
    parallel_for(sample.size(), options.threads, [&](std::size_t k) {
      thread_local Work w;
      const Vec3& q = points[sample[k]];
      const double r = gather(index, points, q, r0, options.min_neighbours, w);
      density[k] = static_cast<double>(w.nbrs.size()) / (std::numbers::pi * r * r);
      const Fit fit = robust_fit(w, q, r);
      if (fit.ok) noise[k] = fit.noise;
    }, kPilotChunk);
    finite_only(noise);
    const double sigma = median(noise);
    if (3.0 * sigma <= r0) break;
    r0 = std::max(2.0 * r0, 3.0 * sigma);
  }
  RadiusChoice choice;
  const double rho = std::max(median(density), 1e-12);
  choice.spacing = 1.0 / std::sqrt(rho);
  choice.noise = median(noise);
  const double theta = options.target_angle_deg * std::numbers::pi / 180.0;
  const double r_noise = std::sqrt(kAngleFactor * choice.noise / (theta * std::sqrt(rho)));
  const double r_count =
      std::sqrt(3.0 * static_cast<double>(options.min_neighbours) / (std::numbers::pi * rho));
  choice.needed = std::max({options.min_radius, r_noise, r_count});
  const double cap = options.max_radius > 0.0 ? options.max_radius
                                              : std::max(kCapFactor * options.min_radius, r_count);
  choice.radius = std::min(choice.needed, std::max(cap, options.min_radius));
  return choice;
}

PointNormals estimate_normals(const PointCloud& cloud, const NormalOptions& options,
                              std::span<const Vec3> reference) {
  return estimate_normals(cloud, KnnIndex(cloud), options, reference);
}

PointNormals estimate_normals(const PointCloud& cloud, const KnnIndex& index,
                              const NormalOptions& options, std::span<const Vec3> reference) {
  check_options(options);
  if (!reference.empty() && reference.size() != cloud.size()) {
    throw InputError("normals: " + std::to_string(reference.size()) + " reference normals for " +
                     std::to_string(cloud.size()) + " points");
  }
  PointNormals out;
  if (options.radius > 0.0) {
    out.radius = options.radius;
    out.choice.radius = options.radius;
    if (index.size() < 3) {
      throw ProcessingError("normals: " + std::to_string(index.size()) +
                            " finite point(s), at least 3 needed");
    }
  } else {
    out.choice = choose_normal_radius(cloud, index, options);
    out.radius = out.choice.radius;
    out.automatic_radius = true;
  }
  out.smooth_radius = options.smooth_radius < 0.0 ? out.radius : options.smooth_radius;
  const std::size_t n = cloud.size();
  const bool smooth = out.smooth_radius > 0.0;
  // Vec3's default constructor leaves memory untouched: the fit passes fill every normal
  // and position from the worker threads (first touching memory is slow on some machines:
  // no serial fill, no full-size array of fits that would be copied into the results).
  reserve_huge(out.normal, n);
  reserve_huge(out.position, n);
  out.normal.resize(n);
  out.position.resize(n);
  // The per-point statistics start at zero; with a second thread they are filled while
  // the grid is built below.
  const auto zero_statistics = [&out, n] {
    reserve_huge(out.noise, n);
    reserve_huge(out.position_sigma, n);
    reserve_huge(out.angle_sigma_rad, n);
    reserve_huge(out.neighbours, n);
    out.noise.assign(n, 0.0);
    out.position_sigma.assign(n, 0.0);
    out.angle_sigma_rad.assign(n, 0.0);
    out.neighbours.assign(n, 0);
    out.edge.assign(n, 0);
  };
  std::jthread zero_fill;
  if (options.threads > 1) {
    zero_fill = std::jthread(zero_statistics);
  } else {
    zero_statistics();
  }
  // Each fit's plane as normal · p = plane_offset (the edge pass and the smoothing's
  // fallback need it); filled, like the normals, by the fit passes.
  const std::unique_ptr<double[]> plane_offset(new double[n]);
  advise_huge_pages(plane_offset.get(), n * sizeof(double));
  const std::vector<Vec3>& points = cloud.points;
  const double r = out.radius;

  const auto orient = [&](std::size_t i, Vec3 nrm) {
    Vec3 side;
    if (!reference.empty() && reference[i].allFinite() && reference[i].squaredNorm() > 0.0) {
      side = reference[i];
    } else if (options.p_V_viewpoint) {
      side = *options.p_V_viewpoint - points[i];
    } else {
      side = Vec3::UnitZ();
    }
    return nrm.dot(side) < 0.0 ? Vec3(-nrm) : nrm;
  };
  // A point's fit into the results (the fits live there: a point with a fit has
  // neighbours > 0). Without smoothing these are final; with it, position_sigma holds the
  // plane's until the projection below replaces it.
  const auto store = [&](std::size_t i, const Fit& f) {
    if (!points[i].allFinite()) {
      out.normal[i] = out.position[i] = Vec3::Constant(kNaN);
      plane_offset[i] = kNaN;
      return;  // the statistics stay zero
    }
    out.position[i] = points[i];
    if (!f.ok) {
      out.normal[i] = orient(i, Vec3::UnitZ());
      plane_offset[i] = 0.0;
      out.noise[i] = out.angle_sigma_rad[i] = out.position_sigma[i] = 0.0;
      out.neighbours[i] = 0;
      return;
    }
    out.normal[i] = f.normal;
    plane_offset[i] = f.normal.dot(f.centroid);
    out.noise[i] = f.noise;
    out.angle_sigma_rad[i] = f.angle_sigma;
    out.position_sigma[i] = smooth ? f.position_sigma : f.noise;
    out.neighbours[i] = f.used;
  };
  const auto has_fit = [&](std::size_t i) { return out.neighbours[i] > 0; };

  const Grid grid_storage(points, r);
  if (zero_fill.joinable()) zero_fill.join();
  const Grid* grid = grid_storage.usable() ? &grid_storage : nullptr;

  // With a region: what each point is needed for, by its horizontal distance beyond the
  // region (the header): 0 its result (in the region), 1 its final normal (the edge
  // refits and projections read it), 2 its first-pass fit (the edge refits read it), 3 a
  // seed's fit (the blends read it), 4 nothing. The passes then skip what is not needed;
  // the every-point passes compute everything and only the results are cut to the region.
  const double blend_r = kBlendRadius * r;
  std::vector<std::uint8_t> level;  // empty: no region
  if (options.region) {
    const double final_reach = std::max(r, out.smooth_radius);
    level.resize(n);
    parallel_for(n, options.threads, [&](std::size_t i) {
      const double d = points[i].allFinite() ? options.region->distance_xy(points[i]) - options.region->half_width
                                             : std::numeric_limits<double>::infinity();
      level[i] = d <= 0.0                                 ? 0
                 : d <= final_reach                       ? 1
                 : d <= final_reach + r                   ? 2
                 : d <= final_reach + r + blend_r         ? 3
                                                          : 4;
    });
  }
  const bool local = !level.empty() && !options.every_point && grid != nullptr;
  const auto needs = [&](std::size_t i, int what) { return !local || level[i] <= what; };
  // the results outside the region as for a point not estimated
  const auto finish = [&] {
    if (level.empty()) return;
    for (std::size_t i = 0; i < n; ++i) {
      if (level[i] == 0) continue;
      out.normal[i] = Vec3::Constant(kNaN);
      out.position[i] = points[i];
      out.noise[i] = out.position_sigma[i] = out.angle_sigma_rad[i] = 0.0;
      out.neighbours[i] = 0;
      out.edge[i] = 0;
    }
  };

  // Pass 1: robust fits. By default at seeds (one per r/2 sub-cube of the grid) only, and
  // every other point blends the fits of the seeds within kBlendRadius · r: the fits of
  // points r/2 apart share most of their neighbours, so the blend is as good a fit at a
  // fraction of the cost. A point whose seeds disagree by more than the crease angle (or
  // with too few seeds around) gets its own fit.
  const auto fit_at = [&](std::size_t i) {
    thread_local Work w;
    const double ri = gather(index, points, points[i], r, options.min_neighbours, w, grid);
    Fit f = robust_fit(w, points[i], ri);
    if (f.ok) f.normal = orient(i, f.normal);
    return f;
  };
  const double cos_edge = std::cos(options.crease_angle_deg * std::numbers::pi / 180.0);
  // The scan's noise (the median σ_q of the fits made: the seeds, an even sample) and the
  // noise above which a fit straddles an edge.
  double scan_noise = 0.0, edge_noise = 0.0;
  const auto set_edge_noise = [&](auto&& indices) {
    std::vector<double> noises;
    for (std::size_t i : indices) {
      if (has_fit(i)) noises.push_back(out.noise[i]);
    }
    scan_noise = median(std::move(noises));
    edge_noise = options.crease_ratio * std::max(scan_noise, 0.02 * r);
  };
  // 1: the fit straddles an edge (its residuals well above the scan's noise)
  std::vector<std::uint8_t> at_edge(n, 0);
  const auto mark_edge = [&](std::size_t i) { at_edge[i] = has_fit(i) && out.noise[i] > edge_noise; };
  if (options.every_point || grid == nullptr) {
    parallel_for(n, options.threads, [&](std::size_t i) {
      store(i, points[i].allFinite() ? fit_at(i) : Fit::none());
    });
    set_edge_noise(std::views::iota(std::size_t{0}, n));
    out.scan_noise = scan_noise;
    parallel_for(n, options.threads, mark_edge);
  } else {
    const Grid seed_grid = grid->lattice(kSeedsPerRadius);
    const std::vector<std::uint32_t>& seeds = seed_grid.order();  // slot k holds seeds[k]
    // the seeds' fits again, compact and in the seed grid's order (its slots) for the blend
    std::vector<Fit> seed_fits;
    reserve_huge(seed_fits, seeds.size());
    seed_fits.resize(seeds.size());
    // the cosine of the angle by which a point's blend may differ from each seed (above)
    std::vector<double> cos_agree(seeds.size());
    parallel_for(seeds.size(), options.threads, [&](std::size_t k) {
      if (!needs(seeds[k], 3)) {
        seed_fits[k] = Fit::none();
        cos_agree[k] = 1.0;
        return;
      }
      seed_fits[k] = fit_at(seeds[k]);
      store(seeds[k], seed_fits[k]);
      cos_agree[k] = std::cos(std::clamp(kBlendAgreementSigmas * seed_fits[k].angle_sigma,
                                         kBlendAgreementDeg * kRadPerDeg, kBlendAgreementMaxDeg * kRadPerDeg));
    });
    {
      // the scan's noise from every stride-th seed (kNoiseSampleSeeds), fitted here when
      // outside what the region needs
      const std::size_t stride = std::max<std::size_t>(1, (seeds.size() + kNoiseSampleSeeds - 1) / kNoiseSampleSeeds);
      std::vector<double> noises((seeds.size() + stride - 1) / stride, kNaN);
      parallel_for(noises.size(), options.threads, [&](std::size_t j) {
        const std::size_t k = j * stride;
        const Fit f = needs(seeds[k], 3) ? seed_fits[k] : fit_at(seeds[k]);
        if (f.ok && f.used > 0) noises[j] = f.noise;
      }, kPilotChunk);
      std::erase_if(noises, [](double x) { return std::isnan(x); });
      scan_noise = median(std::move(noises));
      edge_noise = options.crease_ratio * std::max(scan_noise, 0.02 * r);
    }
    out.scan_noise = scan_noise;
    std::vector<std::uint8_t> is_seed(n, 0);
    for (std::uint32_t i : seeds) is_seed[i] = 1;
    const auto blend = [&](std::size_t i, Fit& f) {
      thread_local std::vector<Neighbour> near;
      thread_local std::vector<Vec3> oriented;  // the seeds' normals on i's side
      seed_grid.radius_slots(points[i], blend_r, near);
      if (near.size() < kMinBlendSeeds) return false;
      oriented.clear();
      Vec3 normal_sum = Vec3::Zero(), centroid_sum = Vec3::Zero();
      double weight_sum = 0.0, noise = 0.0, angle_sigma = 0.0, position_sigma = 0.0, used = 0.0;
      for (Neighbour& nb : near) {
        const Fit& fs = seed_fits[nb.index];
        if (!fs.ok || fs.noise > edge_noise) return false;  // an edge: fit this point itself
        const double t = 1.0 - nb.distance_sq / (blend_r * blend_r);
        const double weight = t * t;
        nb.distance_sq = weight;  // kept for the agreement test below
        oriented.push_back(orient(i, fs.normal));
        normal_sum += weight * oriented.back();
        centroid_sum += weight * fs.centroid;
        noise += weight * fs.noise;
        angle_sigma += weight * fs.angle_sigma;
        position_sigma += weight * fs.position_sigma;
        used += weight * fs.used;
        weight_sum += weight;
      }
      if (!(weight_sum > 0.0) || !(normal_sum.squaredNorm() > 0.0)) return false;
      f.normal = normal_sum.normalized();
      for (std::size_t k = 0; k < near.size(); ++k) {
        if (near[k].distance_sq > 0.0 && oriented[k].dot(f.normal) < cos_agree[near[k].index]) return false;
      }
      f.centroid = centroid_sum / weight_sum;
      f.noise = noise / weight_sum;
      f.angle_sigma = angle_sigma / weight_sum;
      f.position_sigma = position_sigma / weight_sum;
      f.used = static_cast<std::uint32_t>(std::lround(used / weight_sum));
      f.ok = true;
      return true;
    };
    parallel_for(n, options.threads, [&](std::size_t i) {
      if (!needs(i, 2)) return;
      if (!is_seed[i]) {
        Fit f;
        if (!points[i].allFinite()) {
          f = Fit::none();
        } else if (!blend(i, f)) {
          f = fit_at(i);
        }
        store(i, f);
      }
      mark_edge(i);
    });
  }

  // Pass 2: edges. A fit whose residuals are well above the scan's noise straddles an
  // edge; refit it with the neighbours on its own side (normal-difference rejection).
  // the edge points, refitted into their own slots (few: no full-size copy of the fits)
  std::vector<std::size_t> edge_points;
  for (std::size_t i = 0; i < n; ++i) {
    if (at_edge[i] && needs(i, 1)) edge_points.push_back(i);
  }
  std::vector<Fit> refits(edge_points.size(), Fit::none());
  parallel_for(edge_points.size(), options.threads, [&](std::size_t k) {
    const std::size_t i = edge_points[k];
    thread_local Work w;
    const double ri = gather(index, points, points[i], r, options.min_neighbours, w, grid);
    std::sort(w.nbrs.begin(), w.nbrs.end(),
              [](const Neighbour& a, const Neighbour& b) { return a.distance_sq < b.distance_sq; });
    // This point's side: of the well-fitted neighbours' planes, the one its nearest
    // neighbours lie closest to (sum of squared distances over the kSideProbe nearest).
    std::size_t ref = n;  // none
    double best = std::numeric_limits<double>::infinity();
    const std::size_t probe = std::min(kSideProbe, w.nbrs.size());
    for (const auto& nb : w.nbrs) {
      const std::size_t j = nb.index;
      if (j == i || !has_fit(j) || at_edge[j]) continue;
      double sum = 0.0;
      for (std::size_t k = 0; k < probe; ++k) {
        const double e = out.normal[j].dot(points[w.nbrs[k].index]) - plane_offset[j];
        sum += e * e;
      }
      if (sum < best) {
        best = sum;
        ref = j;
      }
    }
    if (ref == n) return;
    set_spatial(points, points[i], w, ri);
    std::size_t kept = 0;
    for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
      const std::size_t m = w.nbrs[j].index;
      const bool same_side = has_fit(m) && !at_edge[m] && out.normal[m].dot(out.normal[ref]) >= cos_edge;
      if (!same_side && m != i) w.spatial[j] = 0.0;
      if (w.spatial[j] > 0.0) ++kept;
    }
    Fit f = Fit::none();
    if (kept >= 3) f = robust_fit(w, points[i], ri);
    if (!f.ok) {
      // too few on this side: take the side's normal as it is
      f.normal = out.normal[ref];
      f.centroid = points[i];
      f.noise = out.noise[ref];
      f.angle_sigma = out.angle_sigma_rad[ref];
      f.position_sigma = out.position_sigma[ref];
      f.used = out.neighbours[ref];
      f.ok = true;
    }
    f.normal = orient(i, f.normal);
    refits[k] = f;
  });
  for (std::size_t k = 0; k < edge_points.size(); ++k) {
    if (refits[k].ok) {
      store(edge_points[k], refits[k]);
      out.edge[edge_points[k]] = 1;
    }
  }
  if (!smooth) {
    finish();
    return out;
  }

  // The optional projection onto a local quadratic. A point's own projection: its
  // quadratic's value at it (at an edge, over the neighbours on its side only).
  const auto project_own = [&](std::size_t i) {
    Fit f;
    f.normal = out.normal[i];
    thread_local Work w;
    gather(index, points, points[i], out.smooth_radius, options.min_neighbours, w,
           out.smooth_radius <= r ? grid : nullptr);
    if (out.edge[i]) {
      // keep the projection on this point's side of the edge
      for (std::size_t j = 0; j < w.nbrs.size(); ++j) {
        const std::size_t m = w.nbrs[j].index;
        if (!has_fit(m) || out.normal[m].dot(f.normal) < cos_edge) w.spatial[j] = 0.0;
      }
    }
    const double noise = std::max(out.noise[i], scan_noise);
    if (const auto proj = quadratic(points, w, points[i], f, noise)) {
      out.position[i] = points[i] + proj->offset * f.normal;
      out.position_sigma[i] = proj->sigma;
    } else {
      // the plane instead: its offset at q (position_sigma is the plane's already)
      out.position[i] = points[i] + (plane_offset[i] - f.normal.dot(points[i])) * f.normal;
    }
  };
  if (options.every_point || grid == nullptr || out.smooth_radius < r) {
    parallel_for(n, options.threads, [&](std::size_t i) {
      if (has_fit(i) && needs(i, 0)) project_own(i);
    });
    finish();
    return out;
  }
  // By default, as the normals: the quadratics are fitted at the seeds (one per r/2
  // sub-cube) and every other point blends the seeds' quadratics within kBlendRadius · r,
  // each evaluated at the point (its offset along the seed's normal, weights as the
  // normals' blend), the variance likewise. A point with fewer than kMinBlendSeeds seeds
  // that have a quadratic, at an edge, or near a seed whose normal differs from its own by
  // more than kBlendAgreementMaxDeg is projected onto its own.
  const Grid seed_grid = grid->lattice(kSeedsPerRadius);
  const std::vector<std::uint32_t>& seeds = seed_grid.order();
  std::vector<std::optional<Quadratic>> seed_quadratics(seeds.size());
  parallel_for(seeds.size(), options.threads, [&](std::size_t k) {
    const std::size_t i = seeds[k];
    if (!has_fit(i) || out.edge[i] || !needs(i, 1)) return;
    thread_local Work w;
    gather(index, points, points[i], out.smooth_radius, options.min_neighbours, w, grid);
    seed_quadratics[k] = fit_quadratic(points, w, points[i], out.normal[i], std::max(out.noise[i], scan_noise));
  }, kPilotChunk);
  const double cos_agree = std::cos(kBlendAgreementMaxDeg * kRadPerDeg);
  parallel_for(n, options.threads, [&](std::size_t i) {
    if (!has_fit(i) || !needs(i, 0)) return;
    thread_local std::vector<Neighbour> near;
    bool blended = false;
    if (!out.edge[i]) {
      seed_grid.radius_slots(points[i], blend_r, near);
      double weight_sum = 0.0, variance = 0.0;
      Vec3 shift = Vec3::Zero();
      bool usable = near.size() >= kMinBlendSeeds;
      for (const Neighbour& nb : near) {
        if (!usable) break;
        const std::optional<Quadratic>& quad = seed_quadratics[nb.index];
        if (!quad || std::abs(quad->normal.dot(out.normal[i])) < cos_agree) {
          usable = false;  // a seed without a quadratic, or a bend
          break;
        }
        const double t = 1.0 - nb.distance_sq / (blend_r * blend_r);
        const double weight = t * t;
        const auto [offset, var] = quad->at(points[i]);
        shift += weight * offset * quad->normal;
        variance += weight * var;
        weight_sum += weight;
      }
      if (usable && weight_sum > 0.0) {
        out.position[i] = points[i] + shift / weight_sum;
        out.position_sigma[i] = std::sqrt(std::max(0.0, variance / weight_sum));
        blended = true;
      }
    }
    if (!blended) project_own(i);
  });
  finish();
  return out;
}

}  // namespace aimpath::cloud
