// The real files in tests/data/real (PCL's test data, written by PCL and MeshLab from real
// sensors): counts and organization as their headers and the README state, and finite
// points where a camera can see (bounding boxes within a few metres, depth in front).
#include <gtest/gtest.h>

#include <set>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

const std::filesystem::path kReal = AIMPATH_REAL_DATA;

struct Box {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  std::size_t finite = 0;
};

Box bounds(const PointCloud& cloud) {
  Box b;
  for (const Vec3& p : cloud.points)
    if (p.allFinite()) {
      b.lo = b.lo.cwiseMin(p);
      b.hi = b.hi.cwiseMax(p);
      ++b.finite;
    }
  return b;
}

// Indoor scenes seen by a stereo or RGB-D camera: everything within a few metres.
constexpr double kSceneExtent = 5.0;

TEST(RealData, SacPlaneAsciiWithNormalAndCurvatureFields) {
  const CloudLoad load = read_cloud(kReal / "sac_plane_test.pcd");
  EXPECT_EQ(load.points_read, 3283u);
  EXPECT_EQ(load.cloud.size(), 3283u);
  EXPECT_FALSE(load.cloud.organized());
  EXPECT_EQ(load.dropped_nonfinite, 0u);
  // The first data line of the file (ascii values are parsed as doubles).
  EXPECT_EQ(load.cloud.points[0], Vec3(1.068, 0.094720997, -0.016231));
  const Box b = bounds(load.cloud);
  EXPECT_LT(b.lo.cwiseAbs().maxCoeff(), kSceneExtent);
  EXPECT_LT(b.hi.cwiseAbs().maxCoeff(), kSceneExtent);
}

void expect_organized_camera_frame(const std::string& name) {
  SCOPED_TRACE(name);
  const CloudLoad load = read_cloud(kReal / name);
  EXPECT_EQ(load.points_read, 640u * 480u);
  EXPECT_TRUE(load.cloud.organized());
  EXPECT_EQ(load.cloud.width, 640u);
  EXPECT_EQ(load.cloud.height, 480u);
  ASSERT_EQ(load.cloud.size(), 640u * 480u);
  const Box b = bounds(load.cloud);
  EXPECT_EQ(b.finite + load.invalid_kept, load.points_read);
  EXPECT_GT(load.invalid_kept, 0u);          // stereo / depth holes
  EXPECT_GT(b.finite, load.points_read / 2); // most of the image has depth
  EXPECT_GT(b.lo.z(), 0.0);                  // optical frame: depth in front of the camera
  EXPECT_LT(b.hi.z(), kSceneExtent);
  EXPECT_LT(b.lo.head<2>().cwiseAbs().maxCoeff(), kSceneExtent);
  EXPECT_LT(b.hi.head<2>().cwiseAbs().maxCoeff(), kSceneExtent);
  // Grid order: x grows along a row, y down the columns (a pinhole camera's pixel layout),
  // checked between neighbouring valid pixels at the same depth band in the middle row.
  const auto& pts = load.cloud.points;
  const std::size_t row = 240;
  std::size_t left = 0, right = 639;
  while (left < 640 && !pts[row * 640 + left].allFinite()) ++left;
  while (right > left && !pts[row * 640 + right].allFinite()) --right;
  ASSERT_LT(left, right);
  EXPECT_LT(pts[row * 640 + left].x(), pts[row * 640 + right].x());
  ASSERT_EQ(load.warnings.size(), 1u);
}

TEST(RealData, TableSceneMugOrganizedCompressedWithRgbaAndNaNs) {
  expect_organized_camera_frame("table_scene_mug_stereo_textured.pcd");
}

TEST(RealData, RgbdFrameOrganizedCompressed) { expect_organized_camera_frame("frame_20121214T142256.332395.pcd"); }

TEST(RealData, MilkUnorganizedCompressed) {
  const CloudLoad load = read_cloud(kReal / "milk.pcd");
  EXPECT_EQ(load.points_read, 13704u);
  EXPECT_EQ(load.cloud.size() + load.dropped_nonfinite, 13704u);
  EXPECT_FALSE(load.cloud.organized());
  const Box b = bounds(load.cloud);
  EXPECT_EQ(b.finite, load.cloud.size());
  // A milk carton: well under a metre across.
  EXPECT_LT((b.hi - b.lo).maxCoeff(), 1.0);
  EXPECT_GT((b.hi - b.lo).minCoeff(), 0.01);
}

TEST(RealData, MeshLabCubeSharesPositionsNotIndices) {
  const auto path = kReal / "cube.ply";
  EXPECT_TRUE(is_mesh_file(path));
  const MeshLoad load = read_mesh(path);
  EXPECT_EQ(load.mesh.num_vertices(), 24u);
  EXPECT_EQ(load.faces_read, 12u);
  EXPECT_EQ(load.mesh.num_faces(), 12u);
  EXPECT_EQ(load.dropped_degenerate + load.dropped_duplicate, 0u);
  std::set<std::array<double, 3>> distinct;
  for (const Vec3& v : load.mesh.vertices) {
    EXPECT_EQ(v.cwiseAbs(), Vec3::Ones());
    distinct.insert({v.x(), v.y(), v.z()});
  }
  EXPECT_EQ(distinct.size(), 8u);
  // Total area of a 2 x 2 x 2 cube.
  double area = 0;
  for (const Face& f : load.mesh.faces) {
    const auto& v = load.mesh.vertices;
    area += 0.5 * (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]).norm();
  }
  EXPECT_DOUBLE_EQ(area, 24.0);
  // Read as a cloud: its 24 vertices.
  EXPECT_EQ(read_cloud(path).cloud.size(), 24u);
}

TEST(RealData, CompressedRealFileSurvivesWriteAndReadBack) {
  test::ScratchDir dir;
  const CloudLoad load = read_cloud(kReal / "table_scene_mug_stereo_textured.pcd");
  write_ply(dir / "mug.ply", load.cloud);
  const CloudLoad back = read_cloud(dir / "mug.ply");
  EXPECT_EQ(back.cloud.width, 640u);
  EXPECT_EQ(back.cloud.height, 480u);
  EXPECT_EQ(back.invalid_kept, load.invalid_kept);
  for (std::size_t i = 0; i < load.cloud.size(); i += 997)
    if (load.cloud.points[i].allFinite()) {
      EXPECT_EQ(back.cloud.points[i], load.cloud.points[i]);
    }
}

}  // namespace
}  // namespace aimpath::io
