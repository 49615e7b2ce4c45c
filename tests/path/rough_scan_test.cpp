// A dense rough scan meshed by the Delaunay mesher's default rule is one surface: a
// transect crosses it corner to corner without meeting a hole (the mesher's own tests,
// tests/surface/delaunay_holes_test.cpp, check the holes themselves).
#include <gtest/gtest.h>

#include <random>

#include "../surface/mesh_test_util.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/transect.hpp"
#include "aimpath/surface/delaunay_mesher.hpp"

namespace aimpath::path {
namespace {

TEST(RoughScan, TransectCrossesADenseRandomSamplingWhole) {
  // 160,000 points over 0.8 m × 0.8 m (2 mm spacing) with 1 cm of height noise: one
  // length for the whole cloud (3 × the median edge) cut it into 207 holes, and a
  // transect across met one.
  std::mt19937 rng(1041);
  std::normal_distribution<double> noise(0.0, 0.01);
  const PointCloud cloud = surface::test::random_field(-0.4, 0.4, -0.4, 0.4, 160'000, 41, [&](double x, double y) {
    return surface::test::seabed_z(x, y) + noise(rng);
  });
  const surface::MeshResult meshed = surface::mesh_delaunay(cloud);
  ASSERT_EQ(meshed.stats.boundary_loops, 1u);
  const auto s = make_mesh_surface(meshed.mesh, mesh_surface_options_for(Orientation::kFace));
  std::vector<raycast::Hit> targets;
  for (const double c : {-0.38, 0.38}) {
    const auto hit = topmost_hit(*s, c, c);
    ASSERT_TRUE(hit.has_value()) << "no surface at " << c;
    targets.push_back(*hit);
  }
  const Trajectory t = plan_transect(*s, targets);  // throws where the surface is interrupted
  ASSERT_GE(t.points.size(), 2u);
  // Corner to corner: the path's horizontal length is at least the straight line's.
  EXPECT_GE(t.points.back().s, 0.76 * std::sqrt(2.0) - 1e-9);
  EXPECT_NEAR(t.points.back().p.x(), 0.38, 1e-9);
  EXPECT_NEAR(t.points.back().p.y(), 0.38, 1e-9);
  for (const TrajectoryPoint& p : t.points) EXPECT_FALSE(p.bridge);
}

}  // namespace
}  // namespace aimpath::path
