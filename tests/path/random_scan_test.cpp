// A uniformly random sampling meshed by the Delaunay mesher's default rule is one
// surface: a transect crosses it corner to corner without meeting a hole (the mesher's own tests,
// tests/surface/delaunay_holes_test.cpp, check the holes themselves).
#include <gtest/gtest.h>

#include "../surface/mesh_test_util.hpp"
#include "aimpath/path/surface_model.hpp"
#include "aimpath/path/transect.hpp"
#include "aimpath/surface/delaunay_mesher.hpp"

namespace aimpath::path {
namespace {

TEST(RandomScan, TransectCrossesARandomSamplingWhole) {
  // 160,000 points uniformly at random over 4 m × 4 m (1 cm spacing): one length for the
  // whole cloud (3 × the median edge) cut it into 194 holes, and a transect across met
  // one ("surface interrupted").
  const PointCloud cloud = surface::test::random_field(-2.0, 2.0, -2.0, 2.0, 160'000, 41, surface::test::seabed_z);
  const surface::MeshResult meshed = surface::mesh_delaunay(cloud);
  ASSERT_EQ(meshed.stats.boundary_loops, 1u);
  const auto s = make_mesh_surface(meshed.mesh, mesh_surface_options_for(Orientation::kFace));
  std::vector<raycast::Hit> targets;
  for (const double c : {-1.95, 1.95}) {
    const auto hit = topmost_hit(*s, c, c);
    ASSERT_TRUE(hit.has_value()) << "no surface at " << c;
    targets.push_back(*hit);
  }
  const Trajectory t = plan_transect(*s, targets);  // throws where the surface is interrupted
  ASSERT_GE(t.points.size(), 2u);
  // Corner to corner: the path's horizontal length is at least the straight line's.
  EXPECT_GE(t.points.back().s, 3.9 * std::sqrt(2.0) - 1e-9);
  EXPECT_NEAR(t.points.back().p.x(), 1.95, 1e-9);
  EXPECT_NEAR(t.points.back().p.y(), 1.95, 1e-9);
  for (const TrajectoryPoint& p : t.points) EXPECT_FALSE(p.bridge);
}

}  // namespace
}  // namespace aimpath::path
