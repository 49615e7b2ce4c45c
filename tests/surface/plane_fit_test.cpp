#include "aimpath/surface/plane_fit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"

namespace aimpath::surface {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// Acceptance bounds of the plane fit for 10,000 points, sigma = 5 mm, 20 % outliers.
constexpr double kNormalTolDeg = 0.5;
constexpr double kOffsetTol = 0.002;  // m
constexpr double kSigma = 0.005;      // m, Gaussian noise along the normal

double angle_deg(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg; }

// Orthonormal pair spanning the plane with normal m.
std::pair<Vec3, Vec3> plane_basis(const Vec3& m) {
  const Vec3 u = m.unitOrthogonal();
  return {u, m.cross(u)};
}

struct Sampled {
  PointCloud cloud;
  Plane truth;
};

// n points on m·p = d over a half_size square around d·m, noise sigma along m, then a
// fraction outlier_fraction of them replaced by points uniform in the box that holds the
// patch grown by 1 m on every side (so some land near the plane, as real clutter does).
Sampled sample_plane(const Vec3& m, double d, std::size_t n, double sigma, double outlier_fraction,
                     std::uint64_t seed, const Vec3& offset = Vec3::Zero(), double half_size = 2.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-half_size, half_size);
  std::normal_distribution<double> noise(0.0, sigma);
  const auto [e1, e2] = plane_basis(m);
  Sampled s;
  const Vec3 centre = d * m;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  const std::size_t outliers = static_cast<std::size_t>(std::round(outlier_fraction * static_cast<double>(n)));
  for (std::size_t i = 0; i < n - outliers; ++i) {
    const Vec3 p = centre + u(rng) * e1 + u(rng) * e2 + noise(rng) * m;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    s.cloud.points.push_back(p);
  }
  lo.array() -= 1.0;
  hi.array() += 1.0;
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uz(lo.z(), hi.z());
  for (std::size_t i = 0; i < outliers; ++i) s.cloud.points.emplace_back(ux(rng), uy(rng), uz(rng));
  // Shuffle so that inliers and outliers are interleaved, as in a real scan.
  std::shuffle(s.cloud.points.begin(), s.cloud.points.end(), rng);
  for (Vec3& p : s.cloud.points) p += offset;
  s.cloud.width = s.cloud.points.size();
  s.truth.m = m;
  s.truth.d = d + m.dot(offset);
  return s;
}

// 20 degrees off -z (the bottom seen from the vehicle), azimuth 30 degrees.
Vec3 tilted_normal(double tilt_deg = 20.0, double azimuth_deg = 30.0) {
  const double t = tilt_deg * kDeg, a = azimuth_deg * kDeg;
  return Vec3(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), -std::cos(t));
}

TEST(FitPlane, TiltedPlaneWithNoiseAndTwentyPercentOutliers) {
  for (double tilt : {10.0, 20.0, 25.0}) {
    const Sampled s = sample_plane(tilted_normal(tilt), 2.0, 10000, kSigma, 0.2, 41);
    const PlaneFit fit = fit_plane(s.cloud);
    EXPECT_LT(angle_deg(fit.plane.m, s.truth.m), kNormalTolDeg) << "tilt " << tilt;
    EXPECT_NEAR(fit.plane.d, s.truth.d, kOffsetTol) << "tilt " << tilt;
    EXPECT_EQ(fit.points, 10000u);
    // 80 % on the plane, minus the 0.3 % beyond 3 sigma, plus the few box outliers
    // that land within the threshold.
    EXPECT_NEAR(fit.inlier_fraction(), 0.80, 0.01) << "tilt " << tilt;
    // The estimated noise and the inlier RMS are sigma to within the sampling error
    // and the 3-sigma truncation (which lowers the RMS by 1.4 %).
    EXPECT_NEAR(fit.noise_sigma, kSigma, 0.1 * kSigma);
    EXPECT_NEAR(fit.rms, kSigma, 0.1 * kSigma);
    EXPECT_NEAR(fit.inlier_threshold, 3.0 * kSigma, 0.3 * kSigma);
    EXPECT_LE(fit.max_abs_residual, fit.inlier_threshold);
    // The inliers are uniform over the 4 m square around d·m: their mean is its centre
    // to 5 standard errors (2/sqrt(3)/sqrt(8000) = 1.3 cm per axis).
    EXPECT_LT((fit.centroid - s.truth.d * s.truth.m).norm(), 0.065);
    EXPECT_NEAR(fit.plane.signed_distance(fit.centroid), 0.0, 1e-12);
  }
}

// Largest distance from the true plane of the fitted plane over the sampled patch (the
// corners of the square around the data's centre): what the tool meets.
double offset_over_patch(const Plane& fitted, const Sampled& s, const Vec3& centre_V, double half_size = 2.0) {
  const auto [e1, e2] = plane_basis(s.truth.m);
  double worst = 0.0;
  for (double a : {-half_size, half_size})
    for (double b : {-half_size, half_size}) {
      // Point of the fitted plane above the true plane's point centre + a e1 + b e2.
      const Vec3 q = centre_V + a * e1 + b * e2;
      const Vec3 on_fit = q - fitted.signed_distance(q) / fitted.m.dot(s.truth.m) * s.truth.m;
      worst = std::max(worst, std::abs(s.truth.signed_distance(on_fit)));
    }
  return worst;
}

TEST(FitPlane, GeoreferencedCloudFarFromTheOriginIsAsAccurate) {
  // The same plane translated 500 km. Recentring keeps the covariance meaningful, where
  // raw coordinates of 5e5 m would lose 5e5^2 · eps = 3e-5 m^2 — as much as sigma^2.
  // d itself is then only as good as the normal times the distance to the origin (1e-6
  // rad × 5.8e5 m = 0.6 m): what must stay accurate is the normal and the plane where
  // the data are, so "d within 2 mm" (kOffsetTol) is checked as the offset over the patch.
  const Vec3 offset(500000.0, -300000.0, 120.0);
  const Sampled near = sample_plane(tilted_normal(), 2.0, 10000, kSigma, 0.2, 42);
  const Sampled far = sample_plane(tilted_normal(), 2.0, 10000, kSigma, 0.2, 42, offset);
  const PlaneFit fit_near = fit_plane(near.cloud);
  const PlaneFit fit_far = fit_plane(far.cloud);
  ASSERT_GT(far.truth.d, 0.0);  // m·offset > 0, so m keeps its direction
  EXPECT_LT(angle_deg(fit_far.plane.m, far.truth.m), kNormalTolDeg);
  EXPECT_LT(offset_over_patch(fit_far.plane, far, near.truth.d * near.truth.m + offset), kOffsetTol);
  EXPECT_LT(offset_over_patch(fit_near.plane, near, near.truth.d * near.truth.m), kOffsetTol);
  // Same data, same seed: the far fit is the near fit moved, up to rounding.
  EXPECT_LT(angle_deg(fit_far.plane.m, fit_near.plane.m), 1e-6);
  EXPECT_EQ(fit_far.inliers, fit_near.inliers);
  EXPECT_NEAR(fit_far.rms, fit_near.rms, 1e-8);
  EXPECT_NEAR((fit_far.centroid - offset - fit_near.centroid).norm(), 0.0, 1e-6);
}

TEST(FitPlane, NormalPointsFromTheOriginTowardsThePlane) {
  struct Case {
    Vec3 m_true;
    double d;
  };
  // A bottom below the vehicle, a ceiling (ice, a hull) above it, a wall to the side.
  for (const Case& c : {Case{-Vec3::UnitZ(), 3.0}, Case{Vec3::UnitZ(), 3.0}, Case{tilted_normal(25, 200), 1.5},
                        Case{-tilted_normal(15, 80), 4.0}, Case{Vec3::UnitY(), 2.0}}) {
    const Sampled s = sample_plane(c.m_true, c.d, 2000, 0.002, 0.1, 43);
    const PlaneFit fit = fit_plane(s.cloud);
    EXPECT_GE(fit.plane.d, 0.0);
    EXPECT_LT(angle_deg(fit.plane.m, c.m_true), kNormalTolDeg) << c.m_true.transpose();
    EXPECT_NEAR(fit.plane.d, c.d, kOffsetTol);
    EXPECT_NEAR(fit.plane.m.norm(), 1.0, 1e-12);
  }
}

TEST(FitPlane, PlaneThroughTheOriginPointsDown) {
  for (const Vec3& m : {tilted_normal(30, 10), Vec3(-tilted_normal(30, 10))}) {
    const Sampled s = sample_plane(m, 0.0, 500, 0.0, 0.0, 44);
    const PlaneFit fit = fit_plane(s.cloud);
    EXPECT_EQ(fit.plane.d, 0.0);
    EXPECT_LT(fit.plane.m.z(), 0.0);
    EXPECT_LT(angle_deg(fit.plane.m, tilted_normal(30, 10)), 1e-6);
  }
}

TEST(OrientedPlane, FlipsToNonNegativeDAndBreaksTheOriginTie) {
  const Plane above = oriented_plane(Vec3(0, 0, -2), Vec3(1, 1, 5));
  EXPECT_EQ(above.m, Vec3::UnitZ());
  EXPECT_DOUBLE_EQ(above.d, 5.0);
  const Plane wall = oriented_plane(Vec3(0, 3, 0), Vec3(1, 0, 2));  // contains the z axis
  EXPECT_EQ(wall.d, 0.0);
  EXPECT_EQ(wall.m, -Vec3::UnitY());
}

TEST(FitPlane, NoiseFreePlaneIsExactAndFlat) {
  const Sampled s = sample_plane(tilted_normal(), 2.0, 1000, 0.0, 0.0, 45);
  const PlaneFit fit = fit_plane(s.cloud);
  EXPECT_LT(angle_deg(fit.plane.m, s.truth.m), 1e-8);
  EXPECT_NEAR(fit.plane.d, 2.0, 1e-12);
  EXPECT_EQ(fit.inliers, 1000u);
  EXPECT_LT(fit.rms, 1e-12);
  EXPECT_EQ(fit.inlier_threshold, PlaneFitOptions{}.min_inlier_threshold);
  EXPECT_TRUE(fit.flat);
}

TEST(FitPlane, FlatVerdictFollowsRmsAndInlierFraction) {
  // Default rule: rms <= 1 cm and inlier fraction >= 0.8.
  const PlaneFit smooth = fit_plane(sample_plane(tilted_normal(), 2.0, 5000, 0.003, 0.05, 46).cloud);
  EXPECT_TRUE(smooth.flat) << smooth.rms << " " << smooth.inlier_fraction();
  const PlaneFit rough = fit_plane(sample_plane(tilted_normal(), 2.0, 5000, 0.02, 0.05, 46).cloud);
  EXPECT_GT(rough.rms, 0.01);
  EXPECT_FALSE(rough.flat);
  const PlaneFit cluttered = fit_plane(sample_plane(tilted_normal(), 2.0, 5000, 0.003, 0.4, 46).cloud);
  EXPECT_LT(cluttered.rms, 0.01);
  EXPECT_LT(cluttered.inlier_fraction(), 0.8);
  EXPECT_FALSE(cluttered.flat);
  // A tool with a 2.5 cm tolerance accepts the rough bottom.
  PlaneFitOptions tolerant;
  tolerant.flat_rms = 0.025;
  EXPECT_TRUE(fit_plane(sample_plane(tilted_normal(), 2.0, 5000, 0.02, 0.05, 46).cloud, tolerant).flat);
}

TEST(FitPlane, ExplicitThresholdIsUsedAsGiven) {
  const Sampled s = sample_plane(tilted_normal(), 2.0, 10000, kSigma, 0.2, 47);
  PlaneFitOptions o;
  o.inlier_threshold = 0.02;
  const PlaneFit fit = fit_plane(s.cloud, o);
  EXPECT_EQ(fit.inlier_threshold, 0.02);
  EXPECT_LT(angle_deg(fit.plane.m, s.truth.m), kNormalTolDeg);
  EXPECT_NEAR(fit.plane.d, s.truth.d, kOffsetTol);
  EXPECT_LE(fit.max_abs_residual, 0.02);
  EXPECT_NEAR(fit.inlier_fraction(), 0.80, 0.01);
}

TEST(FitPlane, SameSeedSameFitAndOtherSeedsAgree) {
  const Sampled s = sample_plane(tilted_normal(), 2.0, 10000, kSigma, 0.3, 48);
  PlaneFitOptions o;
  const PlaneFit a = fit_plane(s.cloud, o);
  const PlaneFit b = fit_plane(s.cloud, o);
  EXPECT_EQ(a.plane.m, b.plane.m);
  EXPECT_EQ(a.plane.d, b.plane.d);
  EXPECT_EQ(a.inliers, b.inliers);
  for (std::uint64_t seed : {2u, 3u, 4u}) {
    o.seed = seed;
    const PlaneFit c = fit_plane(s.cloud, o);
    EXPECT_LT(angle_deg(c.plane.m, s.truth.m), kNormalTolDeg) << "seed " << seed;
    EXPECT_NEAR(c.plane.d, s.truth.d, kOffsetTol) << "seed " << seed;
  }
}

TEST(FitPlane, OrganizedCloudSkipsNaN) {
  Sampled s = sample_plane(tilted_normal(), 2.0, 1200, kSigma, 0.0, 49);
  s.cloud.width = 40;
  s.cloud.height = 30;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < s.cloud.size(); i += 7) s.cloud.points[i] = Vec3(nan, nan, nan);
  const PlaneFit fit = fit_plane(s.cloud);
  EXPECT_EQ(fit.points, 1200u - 172u);  // 172 grid places invalidated
  EXPECT_LT(angle_deg(fit.plane.m, s.truth.m), kNormalTolDeg);
  EXPECT_NEAR(fit.plane.d, s.truth.d, kOffsetTol);
}

TEST(FitPlane, ThreePointsGiveTheirPlane) {
  PointCloud c;
  c.points = {Vec3(1, 0, -2), Vec3(0, 1, -2), Vec3(-1, -1, -2)};
  c.width = 3;
  const PlaneFit fit = fit_plane(c);
  EXPECT_NEAR(angle_deg(fit.plane.m, -Vec3::UnitZ()), 0.0, 1e-9);
  EXPECT_NEAR(fit.plane.d, 2.0, 1e-12);
  EXPECT_EQ(fit.inliers, 3u);
}

void expect_processing_error(const PointCloud& c, const std::string& fragment) {
  try {
    fit_plane(c);
    ADD_FAILURE() << "no error; expected '" << fragment << "'";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(FitPlane, TooFewCollinearOrCoincidentPointsAreProcessingErrors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PointCloud c;
  expect_processing_error(c, "0 finite points, at least 3 needed");
  c.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(nan, 0, 0)};
  c.width = 3;
  expect_processing_error(c, "2 finite points, at least 3 needed");
  c.points.clear();
  for (int i = 0; i < 100; ++i) c.points.push_back(Vec3(500000, 0, -3) + 0.01 * i * Vec3(1, 2, 3));
  c.width = c.points.size();
  expect_processing_error(c, "100 finite points are collinear");
  c.points.assign(10, Vec3(1, 2, 3));
  c.width = 10;
  expect_processing_error(c, "10 finite points coincide");
}

TEST(FitPlane, RejectsOutOfRangeOptionsNamingThem) {
  const Sampled s = sample_plane(tilted_normal(), 2.0, 100, kSigma, 0.0, 50);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    PlaneFitOptions o;
    const char* name;
  };
  std::vector<Case> cases;
  auto add = [&](const char* name, auto set) {
    PlaneFitOptions o;
    set(o);
    cases.push_back({o, name});
  };
  add("max_iterations", [](PlaneFitOptions& o) { o.max_iterations = 0; });
  add("confidence", [](PlaneFitOptions& o) { o.confidence = 0.0; });
  add("confidence", [](PlaneFitOptions& o) { o.confidence = 1.5; });
  add("score_sample", [](PlaneFitOptions& o) { o.score_sample = 2; });
  add("inlier_threshold", [](PlaneFitOptions& o) { o.inlier_threshold = -0.01; });
  add("inlier_threshold", [&](PlaneFitOptions& o) { o.inlier_threshold = nan; });
  add("threshold_sigmas", [](PlaneFitOptions& o) { o.threshold_sigmas = 0.0; });
  add("min_inlier_threshold", [](PlaneFitOptions& o) { o.min_inlier_threshold = -1.0; });
  add("flat_rms", [&](PlaneFitOptions& o) { o.flat_rms = nan; });
  add("flat_inlier_fraction", [](PlaneFitOptions& o) { o.flat_inlier_fraction = 1.2; });
  for (const Case& c : cases) {
    try {
      fit_plane(s.cloud, c.o);
      ADD_FAILURE() << "accepted bad " << c.name;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("PlaneFitOptions.") + c.name), std::string::npos) << e.what();
    }
  }
}

// x y z of an ascii PCD (the io reader is another stage's; this file is PCL's test data).
PointCloud read_ascii_pcd_xyz(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::string line;
  while (std::getline(in, line) && line.rfind("DATA", 0) != 0) {
  }
  PointCloud c;
  double x, y, z;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    if (s >> x >> y >> z) c.points.emplace_back(x, y, z);
  }
  c.width = c.points.size();
  return c;
}

// Reference: the plane with the most points within `t` over every triple a long seeded
// RANSAC draws — what PCL's sac_plane test expects to find.
std::size_t most_points_on_a_plane(const PointCloud& c, double t, Vec3& m_best) {
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<std::size_t> pick(0, c.size() - 1);
  std::size_t best = 0;
  for (int it = 0; it < 3000; ++it) {
    const Vec3 a = c.points[pick(rng)], b = c.points[pick(rng)], d = c.points[pick(rng)];
    const Vec3 n = (b - a).cross(d - a);
    if (n.norm() < 1e-12) continue;
    const Vec3 m = n.normalized();
    std::size_t count = 0;
    for (const Vec3& p : c.points) count += std::abs(m.dot(p - a)) <= t ? 1 : 0;
    if (count > best) {
      best = count;
      m_best = m;
    }
  }
  return best;
}

TEST(FitPlane, RealScanSacPlaneTest) {
  const PointCloud c = read_ascii_pcd_xyz(std::string(AIMPATH_REAL_DATA) + "/sac_plane_test.pcd");
  ASSERT_EQ(c.size(), 3283u);
  PlaneFitOptions o;
  o.inlier_threshold = 0.03;  // PCL's test threshold
  const PlaneFit fixed = fit_plane(c, o);
  Vec3 m_ref;
  const std::size_t ref = most_points_on_a_plane(c, 0.03, m_ref);
  // Least squares on the inliers trades a few border points of the best consensus for
  // a better fit (3 % on this scan).
  EXPECT_GE(static_cast<double>(fixed.inliers), 0.95 * static_cast<double>(ref)) << ref;
  EXPECT_LT(std::min(angle_deg(fixed.plane.m, m_ref), angle_deg(fixed.plane.m, -m_ref)), 3.0);
  const PlaneFit robust = fit_plane(c);
  EXPECT_LT(std::min(angle_deg(robust.plane.m, m_ref), angle_deg(robust.plane.m, -m_ref)), 3.0);
  EXPECT_GT(robust.inlier_fraction(), 0.5);
  EXPECT_LT(robust.rms, 0.03);
  EXPECT_LE(robust.rms, robust.inlier_threshold);
  std::cout << "[ info ] sac_plane_test: fixed 3 cm: inliers " << fixed.inliers << "/" << fixed.points
            << " rms " << fixed.rms << " m=" << fixed.plane.m.transpose() << " d=" << fixed.plane.d
            << "; reference " << ref << "; auto: threshold " << robust.inlier_threshold << " inliers "
            << robust.inliers << " rms " << robust.rms << "\n";
}

TEST(FitPlane, RealScanReadByTheIoStageGivesTheSameFit) {
  // The io stage's PCD reader against the plain ascii parse above: same points, same fit.
  const std::string path = std::string(AIMPATH_REAL_DATA) + "/sac_plane_test.pcd";
  const PointCloud mine = read_ascii_pcd_xyz(path);
  const PointCloud theirs = io::read_cloud(path).cloud;
  ASSERT_EQ(theirs.size(), mine.size());
  const PlaneFit a = fit_plane(mine);
  const PlaneFit b = fit_plane(theirs);
  // The file holds floats: both parses give the same doubles only if both round alike,
  // so compare the fits, not the bits.
  EXPECT_LT(angle_deg(a.plane.m, b.plane.m), 1e-3);
  EXPECT_NEAR(a.plane.d, b.plane.d, 1e-5);
}

TEST(FitPlane, RealOrganizedStereoScanFindsTheTable) {
  // 640 × 480 stereo view of a table with a mug, NaN where stereo failed. The table top
  // is the dominant plane; stereo noise at about 1 m range is a few millimetres.
  const io::CloudLoad load = io::read_cloud(std::string(AIMPATH_REAL_DATA) + "/table_scene_mug_stereo_textured.pcd");
  ASSERT_TRUE(load.cloud.organized());
  std::size_t finite = 0;
  for (const Vec3& p : load.cloud.points) finite += p.allFinite() ? 1 : 0;
  ASSERT_LT(finite, load.cloud.size());  // the scan has NaN holes to skip
  const PlaneFit fit = fit_plane(load.cloud);
  EXPECT_EQ(fit.points, finite);
  EXPECT_GT(fit.inlier_fraction(), 0.5);
  EXPECT_LT(fit.rms, 0.01);
  EXPECT_LE(fit.max_abs_residual, fit.inlier_threshold);
  // The camera (the origin) is above the table: the normal points from it to the table.
  EXPECT_GT(fit.plane.d, 0.1);
  std::cout << "[ info ] table scene: " << finite << " finite of " << load.cloud.size() << "; inliers "
            << fit.inliers << " rms " << fit.rms << " threshold " << fit.inlier_threshold
            << " m=" << fit.plane.m.transpose() << " d=" << fit.plane.d << "\n";
}

}  // namespace
}  // namespace aimpath::surface
