#include "aimpath/surface/organized_mesher.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <tuple>

#include "aimpath/core/error.hpp"
#include "aimpath/surface/topology.hpp"
#include "mesh_test_util.hpp"

namespace aimpath::surface {
namespace {

using test::organized_scan;
using test::range_to_plane;
using test::winding_normal;

// The paper's sonar: 32 beams × 32 pings over ±30°, a flat bottom 2 m below.
constexpr std::size_t kGrid = 32;
constexpr double kHalfAngle = 30.0 * M_PI / 180.0;

PointCloud plane_scan() {
  return organized_scan(kGrid, kGrid, kHalfAngle, [](const Vec3& d) { return range_to_plane(d, -2.0); });
}

// Every face is wound CCW seen from the sensor at the origin, uses only input points
// at their grid place, and vertex normals are unit and on the sensor side.
void expect_faces_sensor_side(const PointCloud& cloud, const MeshResult& r) {
  ASSERT_EQ(r.source_index.size(), r.mesh.vertices.size());
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v) {
    ASSERT_EQ(r.mesh.vertices[v], cloud.points[r.source_index[v]]);
  }
  for (const Face& f : r.mesh.faces) {
    const Vec3 centroid = (r.mesh.vertices[f[0]] + r.mesh.vertices[f[1]] + r.mesh.vertices[f[2]]) / 3.0;
    EXPECT_GT(winding_normal(r.mesh, f).dot(-centroid), 0.0);
  }
  ASSERT_EQ(r.mesh.vertex_normals.size(), r.mesh.vertices.size());
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v) {
    EXPECT_NEAR(r.mesh.vertex_normals[v].norm(), 1.0, 1e-12);
    EXPECT_GT(r.mesh.vertex_normals[v].dot(-r.mesh.vertices[v]), 0.0);
  }
}

TEST(OrganizedMesher, PlaneScanGivesTwoTrianglesPerCell) {
  const PointCloud cloud = plane_scan();
  const MeshResult r = mesh_organized(cloud);
  EXPECT_EQ(r.stats.triangles, 2u * 31u * 31u);
  EXPECT_EQ(r.mesh.faces.size(), 2u * 31u * 31u);
  EXPECT_EQ(r.stats.points_in, kGrid * kGrid);
  EXPECT_EQ(r.stats.points_used, kGrid * kGrid);
  EXPECT_EQ(r.stats.points_dropped, 0u);
  EXPECT_EQ(r.stats.dropped_long_edges, 0u);
  EXPECT_EQ(r.stats.dropped_degenerate, 0u);
  EXPECT_EQ(r.stats.boundary_loops, 1u);
  EXPECT_EQ(r.stats.method, MeshMethod::kOrganized);
  expect_faces_sensor_side(cloud, r);
  // On a plane the normals are the plane's: +z, to rounding.
  for (const Vec3& n : r.mesh.vertex_normals) EXPECT_LT((n - Vec3::UnitZ()).norm(), 1e-9);
}

TEST(OrganizedMesher, NaNPointsAreNeverUsed) {
  PointCloud cloud = plane_scan();
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> pick(0, cloud.size() - 1);
  std::vector<bool> invalid(cloud.size(), false);
  for (int k = 0; k < 60; ++k) {
    const std::size_t i = pick(rng);
    invalid[i] = true;
    cloud.points[i] = Vec3::Constant(std::nan(""));
  }
  // Reference count: a cell gives 2 triangles with 4 valid corners, 1 with 3, none else.
  std::size_t expected = 0;
  for (std::size_t row = 0; row + 1 < kGrid; ++row) {
    for (std::size_t col = 0; col + 1 < kGrid; ++col) {
      const std::size_t i = row * kGrid + col;
      const int valid = !invalid[i] + !invalid[i + 1] + !invalid[i + kGrid] + !invalid[i + kGrid + 1];
      expected += valid == 4 ? 2 : valid == 3 ? 1 : 0;
    }
  }
  const MeshResult r = mesh_organized(cloud);
  EXPECT_EQ(r.stats.triangles, expected);
  std::size_t n_invalid = 0;
  for (bool b : invalid) n_invalid += b;
  EXPECT_EQ(r.stats.points_invalid, n_invalid);
  for (std::uint32_t s : r.source_index) EXPECT_FALSE(invalid[s]);
  for (const Vec3& v : r.mesh.vertices) EXPECT_TRUE(v.allFinite());
  expect_faces_sensor_side(cloud, r);
}

TEST(OrganizedMesher, BoundaryLoopsMatchTopology) {
  // The mesher counts loops from grid cells; the reference walks the mesh topology.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    PointCloud cloud = plane_scan();
    std::bernoulli_distribution drop(0.02 + 0.01 * trial);
    for (Vec3& p : cloud.points) {
      if (drop(rng)) p = Vec3::Constant(std::nan(""));
    }
    const MeshResult r = mesh_organized(cloud);
    EXPECT_EQ(r.stats.boundary_loops, count_boundary_loops(r.mesh, build_topology(r.mesh))) << "trial " << trial;
  }
}

TEST(OrganizedMesher, DepthStepIsNotBridged) {
  // Beams on the far half (columns >= 16) see a bottom 0.5 m deeper.
  PointCloud cloud = plane_scan();
  for (std::size_t row = 0; row < kGrid; ++row) {
    for (std::size_t col = kGrid / 2; col < kGrid; ++col) {
      Vec3& p = cloud.points[row * kGrid + col];
      p *= range_to_plane(p.normalized(), -2.5) / p.norm();
    }
  }
  const MeshResult r = mesh_organized(cloud);
  // The 31 cells across the step lose both triangles; the rest are whole.
  EXPECT_EQ(r.stats.triangles, 2u * 31u * 30u);
  EXPECT_EQ(r.stats.dropped_long_edges, 2u * 31u);
  EXPECT_EQ(r.stats.boundary_loops, 2u);
  for (const Face& f : r.mesh.faces) {
    const bool deep0 = r.source_index[f[0]] % kGrid >= kGrid / 2;
    for (std::uint32_t v : f) EXPECT_EQ(r.source_index[v] % kGrid >= kGrid / 2, deep0);
  }
  expect_faces_sensor_side(cloud, r);
}

TEST(OrganizedMesher, InclinedSurfaceIsKept) {
  // A slope of 40° seen at up to ~70° incidence is a surface, not a discontinuity.
  const Vec3 m = Vec3(std::sin(40.0 * M_PI / 180.0), 0, -std::cos(40.0 * M_PI / 180.0));
  const PointCloud cloud = organized_scan(kGrid, kGrid, kHalfAngle, [&](const Vec3& d) { return 2.0 / m.dot(d); });
  const MeshResult r = mesh_organized(cloud);
  EXPECT_EQ(r.stats.triangles, 2u * 31u * 31u);
  expect_faces_sensor_side(cloud, r);
}

TEST(OrganizedMesher, ShorterDiagonalIsChosen) {
  // A 2×2 cell whose corners 01 and 10 are close: the 01–10 diagonal must be an edge.
  PointCloud cloud;
  cloud.width = 2;
  cloud.height = 2;
  cloud.points = {Vec3(-1, -1, -2), Vec3(0.2, -0.1, -2), Vec3(-0.1, 0.2, -2), Vec3(1, 1, -2)};
  OrganizedMeshOptions options;
  options.discontinuity_k = 100.0;
  const MeshResult r = mesh_organized(cloud, options);
  ASSERT_EQ(r.mesh.faces.size(), 2u);
  for (const Face& f : r.mesh.faces) {
    int has = 0;
    for (std::uint32_t v : f) has += r.source_index[v] == 1 || r.source_index[v] == 2;
    EXPECT_EQ(has, 2);
  }
}

TEST(OrganizedMesher, ExplicitMaxEdge) {
  const PointCloud cloud = plane_scan();
  OrganizedMeshOptions options;
  options.max_edge = 1e-3;  // far shorter than the ~0.08 m grid step
  EXPECT_THROW(mesh_organized(cloud, options), ProcessingError);
  options.max_edge = 1.0;
  EXPECT_EQ(mesh_organized(cloud, options).stats.triangles, 2u * 31u * 31u);
}

TEST(OrganizedMesher, DuplicatePointsGiveDegenerateTriangles) {
  PointCloud cloud = plane_scan();
  cloud.points[kGrid + 1] = cloud.points[kGrid + 2];  // two grid places, one position
  const MeshResult r = mesh_organized(cloud);
  EXPECT_GT(r.stats.dropped_degenerate, 0u);
  for (const Face& f : r.mesh.faces) EXPECT_GT(winding_normal(r.mesh, f).norm(), 0.0);
}

// A stream of pings meshed into one result: each gives what a fresh call gives, whatever
// the result held before (a bigger grid, other holes), and a failed call leaves it empty.
TEST(OrganizedMesher, ReusedResultMatchesFreshCalls) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto ping = [&](std::size_t rows, std::size_t cols, double missing) {
    PointCloud cloud = organized_scan(rows, cols, kHalfAngle, [](const Vec3& d) {
      return range_to_plane(d, -2.0) * (1.0 + 0.05 * std::sin(7.0 * d.x()));
    });
    for (Vec3& p : cloud.points) {
      if (u(rng) < missing) p = Vec3::Constant(std::nan(""));
    }
    return cloud;
  };
  MeshResult reused;
  for (const auto& [rows, cols, missing] : {std::tuple{48u, 40u, 0.0}, std::tuple{32u, 32u, 0.1},
                                            std::tuple{20u, 45u, 0.3}, std::tuple{40u, 48u, 0.02}}) {
    const PointCloud cloud = ping(cols, rows, missing);
    const MeshResult fresh = mesh_organized(cloud);
    mesh_organized(cloud, {}, reused);
    SCOPED_TRACE(std::to_string(rows) + " x " + std::to_string(cols));
    EXPECT_EQ(reused.mesh.faces, fresh.mesh.faces);
    EXPECT_EQ(reused.mesh.vertices, fresh.mesh.vertices);
    EXPECT_EQ(reused.mesh.vertex_normals, fresh.mesh.vertex_normals);
    EXPECT_EQ(reused.source_index, fresh.source_index);
    EXPECT_EQ(reused.stats.triangles, fresh.stats.triangles);
    EXPECT_EQ(reused.stats.points_used, fresh.stats.points_used);
    EXPECT_EQ(reused.stats.points_invalid, fresh.stats.points_invalid);
    EXPECT_EQ(reused.stats.boundary_loops, fresh.stats.boundary_loops);
    EXPECT_EQ(reused.stats.dropped_long_edges, fresh.stats.dropped_long_edges);
    expect_faces_sensor_side(cloud, reused);
  }
  PointCloud empty = ping(8, 8, 0.0);
  for (Vec3& p : empty.points) p = Vec3::Constant(std::nan(""));
  EXPECT_THROW(mesh_organized(empty, {}, reused), ProcessingError);
  EXPECT_TRUE(reused.mesh.faces.empty());
  EXPECT_TRUE(reused.mesh.vertices.empty());
  EXPECT_TRUE(reused.mesh.vertex_normals.empty());
  EXPECT_TRUE(reused.source_index.empty());
  // And the next ping after the failed one is whole again.
  const PointCloud after = ping(30, 30, 0.05);
  mesh_organized(after, {}, reused);
  const MeshResult fresh = mesh_organized(after);
  EXPECT_EQ(reused.mesh.faces, fresh.mesh.faces);
  EXPECT_EQ(reused.mesh.vertices, fresh.mesh.vertices);
  EXPECT_EQ(reused.mesh.vertex_normals, fresh.mesh.vertex_normals);
  EXPECT_EQ(reused.source_index, fresh.source_index);
}

TEST(OrganizedMesher, BadInput) {
  PointCloud cloud = plane_scan();
  PointCloud flat = cloud;
  flat.width = flat.size();
  flat.height = 1;
  EXPECT_THROW(mesh_organized(flat), InputError);
  PointCloud short_grid = cloud;
  short_grid.points.pop_back();
  EXPECT_THROW(mesh_organized(short_grid), InputError);

  OrganizedMeshOptions options;
  options.max_edge = -1.0;
  try {
    mesh_organized(cloud, options);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--max-edge: must be > 0, got -1");
  }
  options.max_edge = std::nan("");
  EXPECT_THROW(mesh_organized(cloud, options), InputError);
  options = {};
  options.discontinuity_k = 0.0;
  EXPECT_THROW(mesh_organized(cloud, options), InputError);
  options = {};
  options.p_VS = Vec3(INFINITY, 0, 0);
  EXPECT_THROW(mesh_organized(cloud, options), InputError);

  PointCloud empty;  // 0 × 2: organized, and nothing to mesh
  empty.height = 2;
  EXPECT_THROW(mesh_organized(empty), ProcessingError);

  PointCloud sparse = cloud;
  for (std::size_t i = 2; i < sparse.size(); ++i) sparse.points[i] = Vec3::Constant(std::nan(""));
  EXPECT_THROW(mesh_organized(sparse), ProcessingError);
  // Valid points but no complete cell: a checkerboard of NaNs.
  PointCloud checker = cloud;
  for (std::size_t i = 0; i < checker.size(); ++i) {
    if ((i / kGrid + i % kGrid) % 2) checker.points[i] = Vec3::Constant(std::nan(""));
  }
  EXPECT_THROW(mesh_organized(checker), ProcessingError);
}

}  // namespace
}  // namespace aimpath::surface
