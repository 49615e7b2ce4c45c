// Synthetic scans against the analytic scene: every noiseless return on the surface,
// nothing in the pipe's shadow, noise and outlier statistics, and invalid specs.
#include "aimpath/scene/sampling.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "aimpath/core/error.hpp"

namespace aimpath::scene {
namespace {

constexpr double kOnSurface = 1e-9;  // see scene_test.cpp

SonarSpec noiseless_sonar() {
  SonarSpec spec;
  spec.range_noise = 0.0;
  return spec;
}

double distance_to_axis(const Pipe& pipe, const Vec3& p) {
  const Vec3 r = p - pipe.p_V_axis;
  return (r - r.dot(pipe.axis_direction()) * pipe.axis_direction()).norm();
}

// Closest distance between the segment a–b and the pipe's axis line, computed in the
// plane orthogonal to the axis (independent of the ray–cylinder code under test).
double segment_to_axis(const Pipe& pipe, const Vec3& a, const Vec3& b) {
  const Vec3 u = pipe.axis_direction();
  auto project = [&](const Vec3& p) {
    const Vec3 r = p - pipe.p_V_axis;
    return Vec3(r - r.dot(u) * u);
  };
  const Vec3 pa = project(a), pb = project(b);
  const Vec3 ab = pb - pa;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp(-pa.dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (pa + s * ab).norm();
}

bool is_nan_point(const Vec3& p) { return p.array().isNaN().all(); }

TEST(ScanMultibeam, OrganizedGridOfBeamsByPings) {
  SonarSpec spec = noiseless_sonar();
  spec.beams = 20;
  spec.pings = 7;
  const LabelledCloud scan = scan_multibeam_labelled(default_scene(), spec);
  EXPECT_EQ(scan.cloud.width, 20u);
  EXPECT_EQ(scan.cloud.height, 7u);
  EXPECT_TRUE(scan.cloud.organized());
  EXPECT_EQ(scan.cloud.size(), 140u);
  EXPECT_EQ(scan.part.size(), 140u);
  // Row = ping: along a row the across-track angle grows towards +y (left).
  const Vec3& first = scan.cloud.points[3 * 20];
  const Vec3& last = scan.cloud.points[3 * 20 + 19];
  ASSERT_FALSE(is_nan_point(first) || is_nan_point(last));
  EXPECT_LT(first.y(), last.y());
}

TEST(ScanMultibeam, NoiselessReturnsLieOnTheSurface) {
  const Scene scene = default_scene();
  const LabelledCloud scan = scan_multibeam_labelled(scene, noiseless_sonar());
  std::size_t bottom = 0, pipe = 0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const Vec3& p = scan.cloud.points[i];
    switch (scan.part[i]) {
      case SurfacePart::kBottom:
        ++bottom;
        EXPECT_LT(std::abs(p.z() - bottom_height(scene, p.x(), p.y())), kOnSurface) << i;
        break;
      case SurfacePart::kPipe:
        ++pipe;
        EXPECT_LT(std::abs(distance_to_axis(*scene.pipe, p) - scene.pipe->radius), kOnSurface) << i;
        break;
      case SurfacePart::kNone:
        EXPECT_TRUE(is_nan_point(p)) << i;
        break;
      case SurfacePart::kOutlier:
        ADD_FAILURE() << "outlier without outlier_fraction at " << i;
    }
  }
  // The default sonar sees both the bottom and the pipe, a 32×32 scan as in the paper.
  EXPECT_EQ(scan.cloud.size(), 1024u);
  EXPECT_GT(bottom, 600u);
  EXPECT_GT(pipe, 50u);
}

TEST(ScanMultibeam, NothingLandsInThePipesShadowAndTheShadowIsReal) {
  const Scene scene = default_scene();
  const SonarSpec spec = noiseless_sonar();
  const Vec3 o_V = spec.X_VS.translation();
  const Pipe& pipe = *scene.pipe;
  // Shadow margin: a ray that grazes the pipe within 1e-9 m is not counted either way.
  constexpr double kGraze = 1e-9;
  const LabelledCloud scan = scan_multibeam_labelled(scene, spec);
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    if (scan.part[i] != SurfacePart::kBottom) continue;
    EXPECT_GT(segment_to_axis(pipe, o_V, scan.cloud.points[i]), pipe.radius - kGraze) << i;
  }
  // Without the pipe, some returns land where the pipe would hide them: the shadow is a
  // real hole in the scan above, not an empty test.
  Scene bare = scene;
  bare.pipe.reset();
  const LabelledCloud open = scan_multibeam_labelled(bare, spec);
  std::size_t shadowed = 0;
  for (std::size_t i = 0; i < open.cloud.size(); ++i) {
    if (open.part[i] != SurfacePart::kBottom) continue;
    if (segment_to_axis(pipe, o_V, open.cloud.points[i]) < pipe.radius &&
        distance_to_axis(pipe, open.cloud.points[i]) > pipe.radius) {
      ++shadowed;
      EXPECT_NE(scan.part[i], SurfacePart::kBottom) << i;
    }
  }
  EXPECT_GT(shadowed, 10u);
}

TEST(ScanMultibeam, RangeNoiseHasTheRequestedSigma) {
  const Scene scene = default_scene();
  SonarSpec spec;
  spec.beams = 100;
  spec.pings = 100;
  spec.range_noise = 0.005;
  spec.seed = 21;
  const LabelledCloud scan = scan_multibeam_labelled(scene, spec);
  const Vec3 o_V = spec.X_VS.translation();
  double sum = 0.0, sum2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    if (scan.part[i] != SurfacePart::kBottom && scan.part[i] != SurfacePart::kPipe) continue;
    const Vec3 d = scan.cloud.points[i] - o_V;
    const auto truth = intersect(scene, o_V, d.normalized(), spec.max_range);
    if (!truth) continue;  // a noisy beam near the pipe's silhouette may miss it
    const double residual = d.norm() - truth->t;
    sum += residual;
    sum2 += residual * residual;
    ++n;
  }
  ASSERT_GT(n, 9000u);
  const double mean = sum / static_cast<double>(n);
  const double sigma = std::sqrt(sum2 / static_cast<double>(n) - mean * mean);
  EXPECT_NEAR(sigma, spec.range_noise, 0.1 * spec.range_noise);
  EXPECT_NEAR(mean, 0.0, 4.0 * spec.range_noise / std::sqrt(static_cast<double>(n)));
}

TEST(ScanMultibeam, SeededAndReproducible) {
  const Scene scene = default_scene();
  SonarSpec spec;
  const PointCloud a = scan_multibeam(scene, spec);
  const PointCloud b = scan_multibeam(scene, spec);
  spec.seed = 2;
  const PointCloud c = scan_multibeam(scene, spec);
  std::size_t same = 0, differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (is_nan_point(a.points[i])) continue;
    EXPECT_EQ(a.points[i], b.points[i]);
    (a.points[i] == c.points[i] ? same : differ) += 1;
  }
  EXPECT_GT(differ, 500u);
}

TEST(ScanMultibeam, OutliersLieBetweenSonarAndSurface) {
  const Scene scene = default_scene();
  SonarSpec spec = noiseless_sonar();
  spec.outlier_fraction = 0.2;
  spec.beams = 64;
  spec.pings = 64;
  const LabelledCloud scan = scan_multibeam_labelled(scene, spec);
  const Vec3 o_V = spec.X_VS.translation();
  std::size_t outliers = 0, returns = 0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    if (scan.part[i] == SurfacePart::kNone) continue;
    ++returns;
    if (scan.part[i] != SurfacePart::kOutlier) continue;
    ++outliers;
    const Vec3 d = scan.cloud.points[i] - o_V;
    const auto truth = intersect(scene, o_V, d, 1e3);
    ASSERT_TRUE(truth);
    EXPECT_GE(truth->t, 1.0 / 0.95 - 1e-9);  // at most 95 % of the true range
    EXPECT_LE(truth->t, 1.0 / 0.25 + 1e-9);
  }
  // Binomial(returns, 0.2): 5 standard deviations either side.
  const double expected = 0.2 * static_cast<double>(returns);
  EXPECT_NEAR(static_cast<double>(outliers), expected, 5.0 * std::sqrt(expected * 0.8));
}

TEST(ScanMultibeam, NoEchoBeyondMaxRangeIsNaN) {
  SonarSpec spec = noiseless_sonar();
  spec.max_range = 0.5;  // the bottom is about 1 m below the sonar
  const LabelledCloud scan = scan_multibeam_labelled(default_scene(), spec);
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    EXPECT_TRUE(is_nan_point(scan.cloud.points[i]));
    EXPECT_EQ(scan.part[i], SurfacePart::kNone);
  }
  // A sonar turned to look up sees nothing either.
  SonarSpec up = noiseless_sonar();
  up.X_VS = Iso3(Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitX()));
  for (const Vec3& p : scan_multibeam(default_scene(), up).points) EXPECT_TRUE(is_nan_point(p));
}

TEST(ScanMultibeam, InvalidSpecsNameTheField) {
  const Scene scene = default_scene();
  auto expect_error = [&](SonarSpec spec, const std::string& field) {
    try {
      scan_multibeam(scene, spec);
      ADD_FAILURE() << "no error for " << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  SonarSpec s;
  s.beams = 0;
  expect_error(s, "SonarSpec.beams");
  s = {};
  s.pings = 0;
  expect_error(s, "SonarSpec.pings");
  s = {};
  s.max_range = -1.0;
  expect_error(s, "SonarSpec.max_range");
  s = {};
  s.range_noise = std::nan("");
  expect_error(s, "SonarSpec.range_noise");
  s = {};
  s.outlier_fraction = 1.5;
  expect_error(s, "SonarSpec.outlier_fraction");
  s = {};
  s.fan_deg = 200.0;
  expect_error(s, "SonarSpec.fan_deg");
  s = {};
  s.tilt_max_deg = 95.0;
  expect_error(s, "SonarSpec.tilt_max_deg");
  s = {};
  s.X_VS.linear() *= 2.0;
  expect_error(s, "SonarSpec.X_VS");
}

TEST(SampleUnorganized, NoiselessPointsOnSurfaceInRegionOutsideHole) {
  const Scene scene = default_scene();
  GridSampling spec;
  spec.noise = 0.0;
  spec.spacing = 0.02;
  spec.hole = Disc{Eigen::Vector2d(0.6, 0.3), 0.2};
  const LabelledCloud s = sample_unorganized_labelled(scene, spec);
  EXPECT_FALSE(s.cloud.organized());
  EXPECT_EQ(s.cloud.width, s.cloud.size());
  std::size_t pipe = 0;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    const Vec3& p = s.cloud.points[i];
    EXPECT_GE(p.x(), spec.region.x_min);
    EXPECT_LE(p.x(), spec.region.x_max);
    EXPECT_GE(p.y(), spec.region.y_min);
    EXPECT_LE(p.y(), spec.region.y_max);
    EXPECT_GE((p.head<2>() - spec.hole->centre).norm(), spec.hole->radius);
    if (s.part[i] == SurfacePart::kPipe) {
      ++pipe;
      EXPECT_LT(std::abs(distance_to_axis(*scene.pipe, p) - scene.pipe->radius), kOnSurface);
    } else {
      ASSERT_EQ(s.part[i], SurfacePart::kBottom);
      EXPECT_LT(std::abs(p.z() - bottom_height(scene, p.x(), p.y())), kOnSurface);
    }
  }
  // 100 × 100 cells minus the hole's π·0.2² / 0.02² ≈ 314 cells (± its rim).
  EXPECT_NEAR(static_cast<double>(s.cloud.size()), 10000.0 - 314.0, 60.0);
  EXPECT_GT(pipe, 500u);  // the pipe crosses the region: 0.3 m of 2 m
}

TEST(SampleUnorganized, NoiseSigmaAndOutliers) {
  const Scene scene = default_scene();
  GridSampling spec;
  spec.spacing = 0.02;  // 10^4 points
  spec.noise = 0.005;
  spec.outlier_fraction = 0.05;
  spec.seed = 9;
  const LabelledCloud s = sample_unorganized_labelled(scene, spec);
  double sum = 0.0, sum2 = 0.0;
  std::size_t n = 0, outliers = 0;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    const Vec3& p = s.cloud.points[i];
    const double residual = p.z() - surface_height(scene, p.x(), p.y());
    if (s.part[i] == SurfacePart::kOutlier) {
      ++outliers;
      EXPECT_GE(std::abs(residual), 0.1 - 1e-12);
      EXPECT_LE(std::abs(residual), 0.5 + 1e-12);
      continue;
    }
    sum += residual;
    sum2 += residual * residual;
    ++n;
  }
  const double mean = sum / static_cast<double>(n);
  const double sigma = std::sqrt(sum2 / static_cast<double>(n) - mean * mean);
  EXPECT_NEAR(sigma, spec.noise, 0.1 * spec.noise);
  const double expected = 0.05 * static_cast<double>(s.cloud.size());
  EXPECT_NEAR(static_cast<double>(outliers), expected, 5.0 * std::sqrt(expected * 0.95));
}

TEST(SampleUnorganized, InvalidSpecsNameTheField) {
  const Scene scene = default_scene();
  auto expect_error = [&](GridSampling spec, const std::string& field) {
    try {
      sample_unorganized(scene, spec);
      ADD_FAILURE() << "no error for " << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  GridSampling g;
  g.spacing = 0.0;
  expect_error(g, "GridSampling.spacing");
  g = {};
  g.spacing = 1e-5;  // 4·10^10 cells
  expect_error(g, "GridSampling.spacing");
  g = {};
  g.noise = -1.0;
  expect_error(g, "GridSampling.noise");
  g = {};
  g.outlier_fraction = -0.1;
  expect_error(g, "GridSampling.outlier_fraction");
  g = {};
  g.region.x_max = g.region.x_min;
  expect_error(g, "GridSampling.region");
  g = {};
  g.hole = Disc{Eigen::Vector2d(0, 0), -1.0};
  expect_error(g, "GridSampling.hole");
}

}  // namespace
}  // namespace aimpath::scene
