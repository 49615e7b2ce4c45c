#include "aimpath/surface/mesher.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/surface/topology.hpp"
#include "mesh_test_util.hpp"

namespace aimpath::surface {
namespace {

using test::winding_normal;

PointCloud seabed_cloud() { return test::jittered_grid(-1.0, 1.0, 0.05, 0.3, 3, test::seabed_z); }

PointCloud plane_scan() {
  return test::organized_scan(32, 32, 30.0 * M_PI / 180.0, [](const Vec3& d) { return test::range_to_plane(d, -2.0); });
}

TEST(Mesher, AutoPicksByOrganization) {
  EXPECT_EQ(build_mesh(plane_scan()).stats.method, MeshMethod::kOrganized);
  EXPECT_EQ(build_mesh(seabed_cloud()).stats.method, MeshMethod::kDelaunay);
  MeshOptions options;
  options.method = MeshMethod::kDelaunay;  // an organized cloud can be meshed as a point set
  const MeshResult r = build_mesh(plane_scan(), options);
  EXPECT_EQ(r.stats.method, MeshMethod::kDelaunay);
  EXPECT_EQ(r.stats.triangles, 2u * 31u * 31u);  // the scan's grid is Delaunay already
}

TEST(Mesher, OrganizedMethodOnUnorganizedCloudIsInputError) {
  MeshOptions options;
  options.method = MeshMethod::kOrganized;
  EXPECT_THROW(build_mesh(seabed_cloud(), options), InputError);
}

TEST(Mesher, ParseMethod) {
  EXPECT_EQ(parse_mesh_method("auto"), MeshMethod::kAuto);
  EXPECT_EQ(parse_mesh_method("organized"), MeshMethod::kOrganized);
  EXPECT_EQ(parse_mesh_method("delaunay"), MeshMethod::kDelaunay);
  EXPECT_THROW(parse_mesh_method("greedy"), InputError);
  EXPECT_THROW(parse_mesh_method(""), InputError);
  EXPECT_EQ(to_string(MeshMethod::kDelaunay), "delaunay");
}

TEST(Mesher, OutlierRemovalDropsSpikes) {
  // Spikes 0.5 m above the seabed: meshed, they make faces far off the surface; the
  // statistical filter removes them first.
  PointCloud cloud = seabed_cloud();
  std::mt19937 rng(4);
  std::uniform_int_distribution<std::size_t> pick(0, cloud.size() - 1);
  for (int k = 0; k < 30; ++k) cloud.points[pick(rng)].z() += 0.5;
  MeshOptions options;
  options.max_edge = 10.0;
  const MeshResult raw = build_mesh(cloud, options);
  options.outlier_k = 8;
  const MeshResult clean = build_mesh(cloud, options);
  EXPECT_GE(clean.stats.points_outliers, 25u);
  EXPECT_EQ(clean.stats.points_in, cloud.size());
  EXPECT_EQ(clean.stats.points_in, clean.stats.points_used + clean.stats.points_dropped);
  auto max_off_surface = [](const MeshResult& r) {
    double worst = 0.0;
    for (const Vec3& p : r.mesh.vertices) worst = std::max(worst, std::abs(p.z() - test::seabed_z(p.x(), p.y())));
    return worst;
  };
  EXPECT_GT(max_off_surface(raw), 0.4);
  EXPECT_LT(max_off_surface(clean), 0.4);
}

TEST(Mesher, VoxelDownsampling) {
  MeshOptions options;
  options.voxel_size = 0.1;  // twice the spacing: about a quarter of the points remain
  const PointCloud cloud = seabed_cloud();
  const MeshResult r = build_mesh(cloud, options);
  EXPECT_EQ(r.stats.method, MeshMethod::kDelaunay);
  EXPECT_GT(r.stats.points_downsampled, cloud.size() / 2);
  EXPECT_EQ(r.stats.points_in, r.stats.points_used + r.stats.points_dropped);
  EXPECT_EQ(r.stats.boundary_loops, 1u);
  for (const Face& f : r.mesh.faces) EXPECT_GT(winding_normal(r.mesh, f).z(), 0.0);
  // An organized cloud downsampled is meshed by Delaunay under auto.
  EXPECT_EQ(build_mesh(plane_scan(), options).stats.method, MeshMethod::kDelaunay);
  options.method = MeshMethod::kOrganized;
  EXPECT_THROW(build_mesh(plane_scan(), options), InputError);
}

TEST(Mesher, BadOptions) {
  const PointCloud cloud = seabed_cloud();
  MeshOptions options;
  options.voxel_size = -0.5;
  try {
    build_mesh(cloud, options);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--voxel: must be > 0, got -0.5");
  }
  options = {};
  options.outlier_std_ratio = std::nan("");
  options.outlier_k = 8;
  EXPECT_THROW(build_mesh(cloud, options), InputError);
  options = {};
  options.max_edge = -1.0;
  EXPECT_THROW(build_mesh(cloud, options), InputError);
  EXPECT_THROW(build_mesh(plane_scan(), options), InputError);
  options = {};
  options.spacing_factor = 0.0;
  EXPECT_THROW(build_mesh(cloud, options), InputError);
  options = {};
  options.discontinuity_k = -1.0;
  EXPECT_THROW(build_mesh(plane_scan(), options), InputError);
}

// Real scans (tests/data/real/README.md) are in a camera optical frame, z forward: the
// camera at the origin looks along +z, so faces must face it (outward normals −z).
void expect_sane_camera_mesh(const MeshResult& r) {
  EXPECT_GT(r.stats.triangles, 1000u);
  std::size_t facing_minus_z = 0;
  for (const Vec3& p : r.mesh.vertices) ASSERT_TRUE(p.allFinite());
  for (const Face& f : r.mesh.faces) {
    const Vec3 n = winding_normal(r.mesh, f);
    facing_minus_z += n.z() < 0.0;
  }
  // Faces point to the camera by construction; nearly all then have −z (a face seen
  // at grazing angle off the optical axis may not).
  EXPECT_GT(static_cast<double>(facing_minus_z), 0.95 * static_cast<double>(r.mesh.faces.size()));
  for (const Vec3& n : r.mesh.vertex_normals) EXPECT_NEAR(n.norm(), 1.0, 1e-9);
}

TEST(MesherRealData, OrganizedStereoScanWithNaNs) {
  const io::CloudLoad load = io::read_cloud(std::string(AIMPATH_REAL_DATA) + "/table_scene_mug_stereo_textured.pcd");
  ASSERT_TRUE(load.cloud.organized());
  const MeshResult r = build_mesh(load.cloud);  // sensor at the origin (camera frame)
  EXPECT_EQ(r.stats.method, MeshMethod::kOrganized);
  EXPECT_EQ(r.stats.points_invalid, load.invalid_kept);
  EXPECT_GT(r.stats.points_invalid, 0u);
  expect_sane_camera_mesh(r);
  for (const Face& f : r.mesh.faces) {
    const Vec3 centroid = (r.mesh.vertices[f[0]] + r.mesh.vertices[f[1]] + r.mesh.vertices[f[2]]) / 3.0;
    EXPECT_GT(winding_normal(r.mesh, f).dot(-centroid), 0.0);
  }
  EXPECT_EQ(r.stats.boundary_loops, count_boundary_loops(r.mesh, build_topology(r.mesh)));
}

TEST(MesherRealData, OrganizedRgbdFrameCutsDepthDiscontinuities) {
  const io::CloudLoad load = io::read_cloud(std::string(AIMPATH_REAL_DATA) + "/frame_20121214T142256.332395.pcd");
  ASSERT_TRUE(load.cloud.organized());
  const MeshResult r = build_mesh(load.cloud);
  expect_sane_camera_mesh(r);
  EXPECT_GT(r.stats.dropped_long_edges, 0u);
}

TEST(MesherRealData, UnorganizedMilkCarton) {
  const io::CloudLoad load = io::read_cloud(std::string(AIMPATH_REAL_DATA) + "/milk.pcd");
  ASSERT_FALSE(load.cloud.organized());
  MeshOptions options;
  options.view_V = Vec3::UnitZ();
  const MeshResult r = build_mesh(load.cloud, options);
  EXPECT_EQ(r.stats.method, MeshMethod::kDelaunay);
  EXPECT_GT(r.stats.points_used, load.cloud.size() / 2);
  expect_sane_camera_mesh(r);
  for (const Face& f : r.mesh.faces) EXPECT_LT(winding_normal(r.mesh, f).z(), 0.0);
}

TEST(MesherRealData, MeshLabCubeWelds) {
  io::MeshLoad load = io::read_mesh(std::string(AIMPATH_REAL_DATA) + "/cube.ply");
  ASSERT_EQ(load.mesh.vertices.size(), 24u);
  ASSERT_EQ(load.mesh.faces.size(), 12u);
  EXPECT_EQ(weld_vertices(load.mesh, 1e-6), 16u);
  EXPECT_EQ(load.mesh.vertices.size(), 8u);
  const MeshTopology t = build_topology(load.mesh);
  EXPECT_EQ(count_boundary_loops(load.mesh, t), 0u);
  for (const auto& n : t.neighbour) {
    for (std::int32_t g : n) EXPECT_NE(g, kNoFace);
  }
}

}  // namespace
}  // namespace aimpath::surface
