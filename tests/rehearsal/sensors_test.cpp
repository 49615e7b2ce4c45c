// The sensors against the exact site: sonar returns within their noise of the true surface,
// sweeps assembled in the reference vehicle frame, the mosaic's median, the DVL's plane,
// the navigation's drift; the site's ray casts and mesh against its analytic heights.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

#include "aimpath/core/error.hpp"
#include "aimpath/rehearsal/scenario.hpp"
#include "aimpath/rehearsal/sensors.hpp"
#include "aimpath/rehearsal/site.hpp"
#include "aimpath/surface/dvl_plane.hpp"

namespace aimpath::rehearsal {
namespace {

Iso3 pose(double x, double y, double z, double yaw_deg) {
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(x, y, z);
  X.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitZ()).toRotationMatrix();
  return X;
}

TEST(Sonar, ReturnsLieWithin3SigmaOfTheTrueSurface) {
  // A whole 32 × 32 sweep of the pipeline site from a yawed, offset vehicle: each return,
  // taken back to W by the true pose, is within 3σ of the site's surface for all but a
  // Gaussian tail (0.27 % expected; ≤ 1 % allowed), never beyond 6σ; with no noise it is on
  // the surface (the ray's hit, 1e-9).
  const Scenario s = load_scenario("pipeline-cleaning");
  SonarSettings so = s.sonar;
  so.dropout = 0.0;
  const Iso3 X_WV = pose(0.1, -0.05, 0.02, 8.0);
  Noise noise(7);
  std::size_t returns = 0, within = 0, beyond6 = 0;
  for (std::size_t row = 0; row < so.pings; ++row) {
    const SonarPing ping = ping_sonar(s.site, so, X_WV, row, 0.0, X_WV, noise);
    for (const Vec3& p : ping.p_V) {
      if (!p.allFinite()) continue;
      const double d = distance_to_surface(s.site, X_WV * p);
      ++returns;
      within += d <= 3.0 * so.range_noise;
      beyond6 += d > 6.0 * so.range_noise;
    }
  }
  EXPECT_GT(returns, 900u);  // the fan sees the bottom and the pipe; a few beams pass the pipe's far side
  EXPECT_GE(static_cast<double>(within) / static_cast<double>(returns), 0.99);
  EXPECT_EQ(beyond6, 0u);
  so.range_noise = 0.0;
  for (std::size_t row = 0; row < so.pings; row += 7) {
    const SonarPing ping = ping_sonar(s.site, so, X_WV, row, 0.0, X_WV, noise);
    for (const Vec3& p : ping.p_V) {
      if (p.allFinite()) {
        EXPECT_LT(distance_to_surface(s.site, X_WV * p), 1e-6);
      }
    }
  }
}

TEST(Sonar, DropoutLosesThatFractionAndMaxRangeCutsFarEchoes) {
  const Scenario s = load_scenario("sediment-sampling");
  SonarSettings so = s.sonar;
  so.dropout = 0.0;
  Noise a(3), b(3);
  std::size_t all = 0, kept = 0;
  for (std::size_t row = 0; row < so.pings; ++row) {
    all += ping_sonar(s.site, so, Iso3::Identity(), row, 0.0, Iso3::Identity(), a).returns;
    kept += ping_sonar(s.site, so, Iso3::Identity(), row, 0.0, Iso3::Identity(), b, 0.3).returns;
  }
  EXPECT_NEAR(static_cast<double>(kept) / static_cast<double>(all), 0.7, 0.05);
  so.max_range = 1.2;  // the bottom is 1.0 m below the sonar: the tilted pings find nothing
  Noise c(3);
  const SonarPing last = ping_sonar(s.site, so, Iso3::Identity(), so.pings - 1, 0.0, Iso3::Identity(), c);
  EXPECT_EQ(last.returns, 0u);
  EXPECT_THROW(ping_sonar(s.site, so, Iso3::Identity(), so.pings, 0.0, Iso3::Identity(), c), InputError);
}

TEST(Sonar, SweepIsAssembledInTheReferenceFrameAndMosaicTakesTheMedian) {
  // Pings taken while the vehicle moves, each placed by its navigation pose: in V_ref the
  // points are where the true surface is seen from V_ref.
  const Scenario s = load_scenario("rough-transect");
  SonarSettings so = s.sonar;
  so.range_noise = 0.0;
  Noise noise(1);
  std::vector<SonarPing> pings;
  for (std::size_t row = 0; row < so.pings; ++row) {
    const Iso3 X = pose(0.002 * static_cast<double>(row), 0.0, 0.0, 0.1 * static_cast<double>(row));
    pings.push_back(ping_sonar(s.site, so, X, row, 0.1 * static_cast<double>(row), X, noise));
  }
  const Iso3 X_ref = pose(0.05, 0.01, 0.0, 2.0);
  const PointCloud sweep = assemble_sweep(pings, so, X_ref);
  ASSERT_EQ(sweep.width, so.beams);
  ASSERT_EQ(sweep.height, so.pings);
  std::size_t finite = 0;
  for (const Vec3& p : sweep.points)
    if (p.allFinite()) {
      ++finite;
      EXPECT_LT(distance_to_surface(s.site, X_ref * p), 1e-6);
    }
  EXPECT_GT(finite, 900u);
  // Median of three: 1, 5, NaN → 3 (two finite: their mean); 1, 2, 9 → 2.
  PointCloud a, b, c;
  a.width = b.width = c.width = 2;
  a.points = {Vec3::Constant(1), Vec3::Constant(1)};
  b.points = {Vec3::Constant(5), Vec3::Constant(2)};
  c.points = {Vec3::Constant(std::nan("")), Vec3::Constant(9)};
  const std::vector<PointCloud> sweeps = {a, b, c};
  const PointCloud m = mosaic(sweeps);
  EXPECT_EQ(m.points[0], Vec3::Constant(3));
  EXPECT_EQ(m.points[1], Vec3::Constant(2));
}

TEST(Dvl, FourBeamsGiveTheFlatBottomsPlane) {
  // The sediment site's bottom: z = −1.5 + 0.02 x. Its unit normal towards the bottom in V is
  // −(−0.02, 0, 1)/|·|; the DVL plane's normal within the beams' noise (2 mm on ~1 m).
  const Scenario s = load_scenario("sediment-sampling");
  Noise noise(5);
  const auto beams = ping_dvl(s.site, s.dvl, Iso3::Identity(), noise);
  ASSERT_EQ(beams.size(), 4u);
  const surface::PlaneFit fit = surface::dvl_plane(beams);
  const Vec3 m_true = -Vec3(-0.02, 0.0, 1.0).normalized();
  EXPECT_LT(std::acos(std::min(1.0, fit.plane.m.dot(m_true))), 0.01);
  EXPECT_NEAR(fit.plane.d, 1.5 / Vec3(-0.02, 0.0, 1.0).norm(), 0.005);
}

TEST(Navigation, IdealByDefaultDriftsWhenAsked) {
  NavigationSettings ideal;
  Navigation nav(ideal, 1);
  const Iso3 X = pose(1, 2, 3, 40);
  EXPECT_TRUE(nav.measure(X, 10.0).isApprox(X, 0.0));
  NavigationSettings drifting;
  drifting.drift_W = Vec3(0.001, 0.0, 0.0);
  Navigation d(drifting, 1);
  EXPECT_NEAR((d.measure(X, 10.0).translation() - X.translation()).x(), 0.01, 1e-12);
  d.jump(Vec3(0, 0.2, 0));
  EXPECT_NEAR((d.measure(X, 10.0).translation() - X.translation()).y(), 0.2, 1e-12);
  Eigen::VectorXd q(2);
  q << 0.123456789, -1.0;
  EXPECT_NEAR(read_encoders(q)[0], 0.12346, 1e-12);
}

TEST(Site, RocksAreHitAndMeshedAtTheirAnalyticHeight) {
  const Scenario s = load_scenario("pipeline-cleaning");
  const Rock& rock = s.site.rocks[0];
  const Vec3 above = rock.centre_W + Vec3(0, 0, 2.0);
  const auto hit = intersect(s.site, above, -Vec3::UnitZ(), 10.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->p_V.z(), rock.centre_W.z() + rock.radius, 1e-12);
  EXPECT_NEAR(hit->n_V.z(), 1.0, 1e-12);
  EXPECT_FALSE(intersect(s.site, rock.centre_W, -Vec3::UnitZ(), 10.0).has_value());  // inside
  const TriangleMesh mesh = site_mesh(s.site, 0.0, 2.0, -1.0, 1.0, 0.05);
  EXPECT_EQ(mesh.vertices.size(), 41u * 41u);
  EXPECT_EQ(mesh.faces.size(), 2u * 40u * 40u);
  for (std::size_t i = 0; i < mesh.vertices.size(); i += 97)
    EXPECT_DOUBLE_EQ(mesh.vertices[i].z(), surface_height(s.site, mesh.vertices[i].x(), mesh.vertices[i].y()));
  EXPECT_THROW(site_mesh(s.site, 0.0, 2.0, -1.0, 1.0, 0.0), InputError);
  const auto geoms = site_geoms(s.site, 0.0, 2.0, -1.0, 1.0);
  EXPECT_EQ(geoms.size(), 1u + 1u + s.site.fouling.size() + s.site.rocks.size());
}

}  // namespace
}  // namespace aimpath::rehearsal
