#include "aimpath/cloud/voxel_grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

// Rounding of a mean of a few coordinates of order 1 (or of 5e5 m after recentring).
constexpr double kCentroidTol = 1e-12;

TEST(VoxelDownsample, CentroidPerOccupiedVoxelOnAHandMadeGrid) {
  // Cubes of 1 m from the bounding-box minimum (0,0,0): 2 points in cube (0,0,0), 3 in
  // cube (1,0,0), 1 in cube (0,0,1), 1 in (1,1,1) — the last also sets the box maximum.
  PointCloud c;
  c.points = {Vec3(0.0, 0.0, 0.0), Vec3(0.5, 0.5, 0.5),                       // cube (0,0,0)
              Vec3(1.1, 0.1, 0.1), Vec3(1.2, 0.2, 0.2), Vec3(1.9, 0.9, 0.3),  // cube (1,0,0)
              Vec3(0.2, 0.4, 1.5),                                            // cube (0,0,1)
              Vec3(1.5, 1.5, 1.5)};                                           // cube (1,1,1)
  c.width = c.points.size();
  const PointCloud out = voxel_downsample(c, 1.0);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out.width, 4u);
  EXPECT_EQ(out.height, 1u);
  // Order: x fastest, then y, then z.
  const Vec3 expected[] = {Vec3(0.25, 0.25, 0.25), Vec3(4.2 / 3, 1.2 / 3, 0.6 / 3), Vec3(0.2, 0.4, 1.5),
                           Vec3(1.5, 1.5, 1.5)};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR((out.points[i] - expected[i]).norm(), 0.0, kCentroidTol) << "voxel " << i;
  }
}

TEST(VoxelDownsample, OrganizedInputSkipsNaNAndComesOutUnorganized) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PointCloud c;
  c.width = 2;
  c.height = 2;
  c.points = {Vec3(0, 0, 0), Vec3(nan, nan, nan), Vec3(0.1, 0, 0), Vec3(3, 0, 0)};
  const PointCloud out = voxel_downsample(c, 0.5);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FALSE(out.organized());
  EXPECT_NEAR((out.points[0] - Vec3(0.05, 0, 0)).norm(), 0.0, kCentroidTol);
  EXPECT_NEAR((out.points[1] - Vec3(3, 0, 0)).norm(), 0.0, kCentroidTol);
}

TEST(VoxelDownsample, GeoreferencedCloudKeepsMillimetres) {
  // 5e5 m from the origin a plain sum of 1000 coordinates would lose ~1e-7 m; accumulating
  // relative to the box minimum keeps the centroid to rounding of the coordinates.
  const Vec3 far(500000.0, 400000.0, -50.0);
  PointCloud c;
  for (int i = 0; i < 1000; ++i) c.points.push_back(far + Vec3(0.001 * (i % 10), 0.0, 0.0));
  c.width = c.points.size();
  const PointCloud out = voxel_downsample(c, 1.0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out.points[0].x() - far.x(), 0.0045, 1e-9);
}

TEST(VoxelDownsample, EmptyCloudGivesEmptyCloud) { EXPECT_TRUE(voxel_downsample(PointCloud{}, 0.1).empty()); }

TEST(VoxelDownsample, RejectsBadVoxelSizeNamingTheArgument) {
  PointCloud c;
  c.points = {Vec3(0, 0, 0), Vec3(1000, 0, 0)};
  c.width = 2;
  for (double bad : {0.0, -0.1, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                     1e-14 /* 1e17 cubes across 1 km */}) {
    try {
      voxel_downsample(c, bad);
      ADD_FAILURE() << "accepted voxel_size " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("voxel_size"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace aimpath::cloud
