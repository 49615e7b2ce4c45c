// Normals at the tool's scale against analytic surfaces sampled with seeded noise and
// outliers: a tilted plane, a sinusoidal seabed, a V-shaped edge.
#include "aimpath/cloud/normals.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <tuple>
#include <vector>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;
// The scan the defaults are made for: a good multibeam, 1.2 cm between points, 5 mm range noise.
constexpr double kSpacing = 0.012;
constexpr double kSigma = 0.005;
// The goals for the approach axis at the default settings.
constexpr double kMedianGoalDeg = 3.0;
constexpr double kWorstGoalDeg = 10.0;

// z = h(x, y) with its exact upward unit normal.
struct Height {
  std::function<double(double, double)> h;
  std::function<Vec3(double, double)> normal;
};

Height tilted_plane() {
  const Vec3 m = Vec3(-0.25, 0.15, 1.0).normalized();  // ~17° tilt
  return {[](double x, double y) { return -1.5 + 0.25 * x - 0.15 * y; },
          [m](double, double) { return m; }};
}

// 3 cm waves of 1.2 m and 0.8 m wavelength (the built-in scene's kind of bottom).
Height sinusoid() {
  const double kx = 2 * std::numbers::pi / 1.2, ky = 2 * std::numbers::pi / 0.8;
  return {[=](double x, double y) { return -1.5 + 0.03 * std::sin(kx * x) + 0.02 * std::cos(ky * y); },
          [=](double x, double y) {
            return Vec3(-0.03 * kx * std::cos(kx * x), 0.02 * ky * std::sin(ky * y), 1.0).normalized();
          }};
}

// A 90° valley z = |x| (two planes meeting in an edge along y).
Height valley() {
  return {[](double x, double) { return -1.5 + std::abs(x); },
          [](double x, double) { return Vec3(x < 0 ? 1.0 : -1.0, 0.0, 1.0).normalized(); }};
}

struct Sampled {
  PointCloud cloud;
  std::vector<Vec3> truth;      // the exact surface point under each sample (NaN: outlier)
  std::vector<Vec3> true_normal;
};

// One point per cell of `spacing`, jittered uniformly in the cell, z noise N(0, sigma);
// a fraction of the points moved ±(0.1–0.5) m in z (outliers, truth NaN).
Sampled sample(const Height& s, double half, double spacing, double sigma, double outliers,
               std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(0.0, 1.0), far(0.1, 0.5);
  std::normal_distribution<double> noise(0.0, sigma);
  Sampled out;
  const int cells = static_cast<int>(std::round(2 * half / spacing));
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      const double x = -half + (i + jitter(rng)) * spacing;
      const double y = -half + (j + jitter(rng)) * spacing;
      const double z = s.h(x, y);
      const bool outlier = jitter(rng) < outliers;
      const double off = outlier ? (jitter(rng) < 0.5 ? -1 : 1) * far(rng) : noise(rng);
      out.cloud.points.emplace_back(x, y, z + off);
      out.truth.push_back(outlier ? Vec3::Constant(NAN) : Vec3(x, y, z));
      out.true_normal.push_back(s.normal(x, y));
    }
  }
  out.cloud.width = out.cloud.points.size();
  return out;
}

double angle(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

struct Errors {
  std::vector<double> angle_deg;    // per evaluated point
  std::vector<double> position;     // |n·(p − truth)| after the estimate (smoothed or not)
  std::vector<double> angle_sigma_deg;
};

// Errors over the inlier points at least `margin` inside the sampled square (the fit
// there has its whole neighbourhood) that satisfy keep(x).
Errors errors(const Sampled& s, const PointNormals& n, double half, double margin,
              const std::function<bool(double)>& keep = [](double) { return true; }) {
  Errors e;
  for (std::size_t i = 0; i < s.truth.size(); ++i) {
    const Vec3& t = s.truth[i];
    if (!t.allFinite() || std::abs(t.x()) > half - margin || std::abs(t.y()) > half - margin) continue;
    if (!keep(t.x())) continue;
    e.angle_deg.push_back(angle(n.normal[i], s.true_normal[i]) / kDeg);
    e.position.push_back(std::abs(s.true_normal[i].dot(n.position[i] - t)));
    e.angle_sigma_deg.push_back(n.angle_sigma_rad[i] / kDeg);
  }
  return e;
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

TEST(Normals, ExactPlaneGivesItsNormalOnTheSensorSide) {
  const Sampled s = sample(tilted_plane(), 0.3, 0.02, 0.0, 0.0, 1);
  const PointNormals n = estimate_normals(s.cloud);
  ASSERT_EQ(n.normal.size(), s.cloud.size());
  EXPECT_TRUE(n.automatic_radius);
  EXPECT_GE(n.radius, kDefaultToolRadius);  // never below the tool's footprint
  const Vec3 m = s.true_normal[0];
  for (std::size_t i = 0; i < n.normal.size(); ++i) {
    // exact data: only rounding (1e-9 rad is far above double eps, far below any tool)
    ASSERT_LT(angle(n.normal[i], m), 1e-9) << i;
    ASSERT_LT(n.noise[i], 1e-9);
    ASSERT_EQ(n.edge[i], 0);
  }
  // A sensor below the plane: the other side.
  NormalOptions below;
  below.p_V_viewpoint = Vec3(0.0, 0.0, -10.0);
  const PointNormals flipped = estimate_normals(s.cloud, below);
  EXPECT_LT(angle(flipped.normal[7], -m), 1e-9);
  // A reference normal per point wins over the viewpoint.
  const std::vector<Vec3> up(s.cloud.size(), Vec3::UnitZ());
  EXPECT_LT(angle(estimate_normals(s.cloud, below, up).normal[7], m), 1e-9);
}

TEST(Normals, NoisyTiltedPlaneWithOutliersMeetsTheGoals) {
  const Sampled s = sample(tilted_plane(), 0.5, kSpacing, kSigma, 0.05, 2);  // 5 % outliers
  const PointNormals n = estimate_normals(s.cloud);
  // the automatic radius: above the tool, near the expected "about 5 cm" (measured 5.8 cm)
  EXPECT_GE(n.radius, kDefaultToolRadius);
  EXPECT_LT(n.radius, 0.08);
  EXPECT_NEAR(n.choice.noise, kSigma, 0.15 * kSigma);  // the pilot's median, ±15 %
  EXPECT_NEAR(n.choice.spacing, kSpacing, 0.15 * kSpacing);
  const Errors e = errors(s, n, 0.5, n.radius);
  EXPECT_LT(quantile(e.angle_deg, 0.5), kMedianGoalDeg);  // measured 1.4°
  EXPECT_LT(quantile(e.angle_deg, 1.0), kWorstGoalDeg);   // measured 6.0°
  // the predicted 1σ matches the measured RMS (±30 %: thousands of points, but the
  // prediction ignores the spatial correlation of neighbouring fits)
  EXPECT_NEAR(rms(e.angle_sigma_deg), rms(e.angle_deg), 0.3 * rms(e.angle_deg));
  // not smoothed: the positions are the input's
  for (std::size_t i = 0; i < s.cloud.size(); ++i) ASSERT_EQ(n.position[i], s.cloud.points[i]);
}

TEST(Normals, NoisySinusoidMeetsTheGoalsAndSmoothingHalvesThePositionError) {
  const Sampled s = sample(sinusoid(), 0.5, kSpacing, kSigma, 0.02, 3);
  const PointNormals n = estimate_normals(s.cloud);
  const Errors e = errors(s, n, 0.5, n.radius);
  EXPECT_LT(quantile(e.angle_deg, 0.5), kMedianGoalDeg);  // measured 1.3°
  EXPECT_LT(quantile(e.angle_deg, 1.0), kWorstGoalDeg);   // measured 5.5°
  EXPECT_NEAR(rms(e.position), kSigma, 0.1 * kSigma);     // raw: the noise itself
  NormalOptions o;
  o.smooth_radius = kSmoothAtNormalRadius;
  const PointNormals sm = estimate_normals(s.cloud, o);
  EXPECT_EQ(sm.smooth_radius, sm.radius);
  const Errors es = errors(s, sm, 0.5, n.radius);
  EXPECT_LT(rms(es.position), 0.6 * kSigma);  // the goal; measured 0.26 σ
  EXPECT_LT(quantile(es.position, 1.0), 2.0 * kSigma);
  // the predicted position 1σ of the smoothed points matches (±30 %)
  std::vector<double> predicted;
  for (std::size_t i = 0; i < s.truth.size(); ++i) {
    if (s.truth[i].allFinite() && std::abs(s.truth[i].x()) < 0.5 - n.radius &&
        std::abs(s.truth[i].y()) < 0.5 - n.radius)
      predicted.push_back(sm.position_sigma[i]);
  }
  EXPECT_NEAR(rms(predicted), rms(es.position), 0.3 * rms(es.position));
}

// A 90° valley: within a fit radius of the edge a plain PCA mixes the two sides. The edge
// refit keeps each point's normal on its own side.
TEST(Normals, ValleyEdgeStaysSharp) {
  const Sampled s = sample(valley(), 0.4, kSpacing, kSigma, 0.0, 4);
  NormalOptions o;
  const PointNormals n = estimate_normals(s.cloud, o);
  o.crease_ratio = 1e9;  // no edge refit: the plain robust PCA
  const PointNormals plain = estimate_normals(s.cloud, o);
  std::size_t flagged = 0;
  for (auto f : n.edge) flagged += f;
  EXPECT_GT(flagged, 0u);
  const auto band = [](double lo, double hi) {
    return [lo, hi](double x) { return std::abs(x) >= lo && std::abs(x) < hi; };
  };
  const Errors e1 = errors(s, n, 0.4, n.radius, band(0.01, 0.02));
  const Errors p1 = errors(s, plain, 0.4, n.radius, band(0.01, 0.02));
  // 1–2 cm from the edge: measured median 4.0° with the refit, 14° without
  EXPECT_LT(quantile(e1.angle_deg, 0.5), 0.5 * quantile(p1.angle_deg, 0.5));
  EXPECT_LT(quantile(e1.angle_deg, 1.0), 20.0);
  // from 3 cm (half the radius) on, within the worst-case goal (measured 8.6°)
  const Errors e3 = errors(s, n, 0.4, n.radius, band(0.03, 1.0));
  EXPECT_LT(quantile(e3.angle_deg, 1.0), kWorstGoalDeg);
  // smoothing there does not round the edge off: a corner rounded over the radius would be
  // ~(√2 − 1) · r/√2 ≈ 17 mm off; measured 4 mm at the worst
  o.crease_ratio = NormalOptions{}.crease_ratio;
  o.smooth_radius = kSmoothAtNormalRadius;
  const PointNormals sm = estimate_normals(s.cloud, o);
  const Errors es = errors(s, sm, 0.4, n.radius, band(0.0, 0.02));
  EXPECT_LT(rms(es.position), kSigma);
}

TEST(Normals, RadiusFollowsNoiseAndIsHonouredWhenGiven) {
  const Sampled a = sample(tilted_plane(), 0.3, kSpacing, kSigma, 0.0, 5);
  const Sampled b = sample(tilted_plane(), 0.3, kSpacing, 4 * kSigma, 0.0, 5);
  const PointNormals na = estimate_normals(a.cloud), nb = estimate_normals(b.cloud);
  // r ∝ √σ: four times the noise, twice the radius (±25 %: the noise estimates' spread)
  EXPECT_NEAR(nb.choice.needed / na.choice.needed, 2.0, 0.5);
  NormalOptions given;
  given.radius = 0.04;
  const PointNormals g = estimate_normals(a.cloud, given);
  EXPECT_FALSE(g.automatic_radius);
  EXPECT_EQ(g.radius, 0.04);
  // a footprint above the noise's need: the radius is the footprint
  NormalOptions wide;
  wide.min_radius = 0.1;
  EXPECT_EQ(estimate_normals(a.cloud, wide).radius, 0.1);
}

// The default fits at seeds r/2 apart and blends between them; fitting every point is the
// reference. Against the exact normals the blend is no worse (it averages the seeds' noise),
// and it stays within a few degrees of the reference fits, also across the valley's edge.
TEST(Normals, SeedBlendIsAsGoodAsFittingEveryPoint) {
  for (const auto& [surface, outliers] : {std::pair{sinusoid(), 0.05}, std::pair{valley(), 0.0}}) {
    const Sampled s = sample(surface, 0.4, kSpacing, kSigma, outliers, 8);
    NormalOptions every;
    every.every_point = true;
    const PointNormals blend = estimate_normals(s.cloud), full = estimate_normals(s.cloud, every);
    ASSERT_EQ(blend.radius, full.radius);
    const Errors eb = errors(s, blend, 0.4, blend.radius), ef = errors(s, full, 0.4, full.radius);
    EXPECT_LE(quantile(eb.angle_deg, 0.5), quantile(ef.angle_deg, 0.5) * 1.05);
    // the worst: within the goal, or (at the valley's edge itself, where no normal is
    // right) no worse than the reference's
    EXPECT_LE(quantile(eb.angle_deg, 1.0), std::max(kWorstGoalDeg, quantile(ef.angle_deg, 1.0)));
    std::vector<double> apart_deg;
    for (std::size_t i = 0; i < s.cloud.size(); ++i) {
      if (s.truth[i].allFinite()) apart_deg.push_back(angle(blend.normal[i], full.normal[i]) / kDeg);
    }
    EXPECT_LT(quantile(apart_deg, 0.5), 2.0);
    EXPECT_LT(quantile(apart_deg, 0.99), 6.0);
  }
}

// Every result, bit for bit, whatever the number of threads and from run to run: on a
// seabed with outliers, smoothed (the pilot, seeds, blends, own fits and the projection),
// and across the valley's edge (the edge refits).
TEST(Normals, ThreadsGiveTheSameResult) {
  for (const auto& [surface, outliers, smooth] :
       {std::tuple{sinusoid(), 0.02, true}, std::tuple{valley(), 0.0, false}}) {
    const Sampled s = sample(surface, 0.3, kSpacing, kSigma, outliers, 6);
    NormalOptions one, two;
    one.threads = 1;
    two.threads = 2;
    one.smooth_radius = two.smooth_radius = smooth ? kSmoothAtNormalRadius : 0.0;
    const PointNormals a = estimate_normals(s.cloud, one), b = estimate_normals(s.cloud, two),
                       again = estimate_normals(s.cloud, two);
    ASSERT_EQ(a.radius, b.radius);
    ASSERT_EQ(a.choice.noise, b.choice.noise);
    std::size_t edges = 0;
    for (const PointNormals* c : {&b, &again}) {
      for (std::size_t i = 0; i < s.cloud.size(); ++i) {
        ASSERT_EQ(a.normal[i], c->normal[i]) << i;
        ASSERT_EQ(a.position[i], c->position[i]) << i;
        ASSERT_EQ(a.noise[i], c->noise[i]) << i;
        ASSERT_EQ(a.position_sigma[i], c->position_sigma[i]) << i;
        ASSERT_EQ(a.angle_sigma_rad[i], c->angle_sigma_rad[i]) << i;
        ASSERT_EQ(a.neighbours[i], c->neighbours[i]) << i;
        ASSERT_EQ(a.edge[i], c->edge[i]) << i;
        edges += c->edge[i];
      }
    }
    if (!smooth) {
      EXPECT_GT(edges, 0u);  // the valley's refits were compared too
    }
  }
}

// A region (a strip across the sample, over the valley's edge) gives, at each point in
// it, the very result of the estimate over the whole cloud: every fit a point's result
// depends on is made wherever it lies (NormalOptions::region), so nothing is compared
// to a tolerance. A point outside is as if not estimated.
TEST(Normals, RegionGivesTheSameResultInItAsEstimatingEverywhere) {
  for (const auto& [surface, outliers, smooth, has_edge] :
       {std::tuple{sinusoid(), 0.02, true, false}, std::tuple{valley(), 0.0, false, true},
        std::tuple{valley(), 0.0, true, true}}) {
    const Sampled s = sample(surface, 0.3, kSpacing, kSigma, outliers, 8);
    NormalOptions everywhere;
    everywhere.smooth_radius = smooth ? kSmoothAtNormalRadius : 0.0;
    NormalOptions local = everywhere;
    NormalRegion region;
    region.segments_xy.push_back({Eigen::Vector2d(-0.2, -0.1), Eigen::Vector2d(0.15, 0.05)});
    region.half_width = 0.04;
    local.region = region;
    const PointNormals a = estimate_normals(s.cloud, everywhere), b = estimate_normals(s.cloud, local);
    ASSERT_EQ(a.radius, b.radius);
    std::size_t inside = 0, edges = 0, smoothed = 0;
    for (std::size_t i = 0; i < s.cloud.size(); ++i) {
      const Vec3& p = s.cloud.points[i];
      if (region.contains(p)) {
        ++inside;
        ASSERT_EQ(a.normal[i], b.normal[i]) << i;
        ASSERT_EQ(a.position[i], b.position[i]) << i;
        ASSERT_EQ(a.noise[i], b.noise[i]) << i;
        ASSERT_EQ(a.position_sigma[i], b.position_sigma[i]) << i;
        ASSERT_EQ(a.angle_sigma_rad[i], b.angle_sigma_rad[i]) << i;
        ASSERT_EQ(a.neighbours[i], b.neighbours[i]) << i;
        ASSERT_EQ(a.edge[i], b.edge[i]) << i;
        edges += b.edge[i];
        smoothed += b.position[i] != p;
      } else {
        ASSERT_TRUE(std::isnan(b.normal[i].x())) << i;
        ASSERT_EQ(b.position[i], p) << i;
        ASSERT_EQ(b.neighbours[i], 0u) << i;
        ASSERT_EQ(b.noise[i], 0.0) << i;
      }
    }
    // the strip holds a fair share, its edge points were refitted, its points smoothed
    EXPECT_GT(inside, 200u);
    EXPECT_LT(inside, s.cloud.size() / 4);
    if (has_edge) EXPECT_GT(edges, 0u);
    if (smooth) EXPECT_GT(smoothed, inside / 2);
  }
}

TEST(Normals, RegionDistanceIsToTheNearestSegment) {
  NormalRegion region;
  region.segments_xy.push_back({Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.0, 0.0)});
  region.segments_xy.push_back({Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(1.0, 1.0)});
  region.half_width = 0.1;
  EXPECT_DOUBLE_EQ(region.distance_xy(Vec3(0.5, 0.3, 7.0)), 0.3);   // beside the first, z ignored
  EXPECT_DOUBLE_EQ(region.distance_xy(Vec3(-0.3, 0.4, 0.0)), 0.5);  // beyond its end
  EXPECT_DOUBLE_EQ(region.distance_xy(Vec3(1.2, 0.5, 0.0)), 0.2);   // beside the second
  EXPECT_TRUE(region.contains(Vec3(0.5, -0.1, 0.0)));
  EXPECT_FALSE(region.contains(Vec3(0.5, -0.11, 0.0)));
  NormalRegion disc;
  disc.segments_xy.push_back({Eigen::Vector2d(2.0, 2.0), Eigen::Vector2d(2.0, 2.0)});
  EXPECT_DOUBLE_EQ(disc.distance_xy(Vec3(5.0, 6.0, 0.0)), 5.0);
  EXPECT_TRUE(std::isinf(NormalRegion{}.distance_xy(Vec3::Zero())));
}

TEST(Normals, NonFinitePointsOfAnOrganizedCloudKeepTheirPlace) {
  Sampled s = sample(tilted_plane(), 0.2, 0.02, 0.0, 0.0, 7);
  s.cloud.points[5] = Vec3::Constant(NAN);
  s.cloud.height = 20;
  s.cloud.width = s.cloud.points.size() / 20;
  const PointNormals n = estimate_normals(s.cloud);
  EXPECT_FALSE(n.normal[5].allFinite());
  EXPECT_EQ(n.neighbours[5], 0u);
  EXPECT_LT(angle(n.normal[6], s.true_normal[6]), 1e-9);
}

TEST(Normals, BadInputThrows) {
  PointCloud two;
  two.points = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  two.width = 2;
  EXPECT_THROW(estimate_normals(two), ProcessingError);
  const Sampled s = sample(tilted_plane(), 0.1, 0.02, 0.0, 0.0, 8);
  NormalOptions bad;
  bad.radius = -1.0;
  try {
    estimate_normals(s.cloud, bad);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("radius"));
  }
  const std::vector<Vec3> wrong(3, Vec3::UnitZ());
  EXPECT_THROW(estimate_normals(s.cloud, {}, wrong), InputError);
}

}  // namespace
}  // namespace aimpath::cloud
