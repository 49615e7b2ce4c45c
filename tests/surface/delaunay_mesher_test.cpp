#include "aimpath/surface/delaunay_mesher.hpp"

#include <gtest/gtest.h>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <iterator>
#include <limits>
#include <cmath>
#include <random>
#include <set>

#include "aimpath/core/error.hpp"
#include "aimpath/surface/mesh_ops.hpp"
#include "aimpath/surface/topology.hpp"
#include "mesh_test_util.hpp"

namespace aimpath::surface {
namespace {

using test::jittered_grid;
using test::seabed_z;
using test::winding_normal;

constexpr double kSpacing = 0.05;  // metres between grid points
constexpr double kJitter = 0.3;    // fraction of the spacing

PointCloud seabed_cloud(std::uint32_t seed = 3) {
  return jittered_grid(-1.0, 1.0, kSpacing, kJitter, seed, seabed_z);
}

// Every vertex is an input point, every face faces the sensor (normal · −view > 0) and
// every vertex normal is a unit vector on that side.
void expect_valid_mesh(const PointCloud& cloud, const MeshResult& r, const Vec3& view_V) {
  ASSERT_EQ(r.source_index.size(), r.mesh.vertices.size());
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v) {
    ASSERT_EQ(r.mesh.vertices[v], cloud.points[r.source_index[v]]);
  }
  for (const Face& f : r.mesh.faces) EXPECT_GT(winding_normal(r.mesh, f).dot(-view_V), 0.0);
  ASSERT_EQ(r.mesh.vertex_normals.size(), r.mesh.vertices.size());
  for (const Vec3& n : r.mesh.vertex_normals) {
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
    EXPECT_GT(n.dot(-view_V), 0.0);
  }
}

TEST(DelaunayMesher, SinusoidalSeabed) {
  const PointCloud cloud = seabed_cloud();
  const MeshResult r = mesh_delaunay(cloud);
  expect_valid_mesh(cloud, r, -Vec3::UnitZ());
  EXPECT_EQ(r.stats.method, MeshMethod::kDelaunay);
  EXPECT_EQ(r.stats.points_in, cloud.size());
  EXPECT_EQ(r.stats.points_used, cloud.size());  // a jittered grid has no isolated point
  EXPECT_EQ(r.stats.boundary_loops, 1u);
  // By default no global length: the local rule (delaunay_holes_test.cpp).
  EXPECT_EQ(r.stats.max_edge, 0.0);
  EXPECT_EQ(r.stats.spacing_factor, 5.0);

  // Vertices are input points, hence exactly on the surface.
  for (const Vec3& p : r.mesh.vertices) EXPECT_EQ(p.z(), seabed_z(p.x(), p.y()));
  // At the centroid c of a triangle with vertices x_i, the linear interpolant differs from
  // f by ½·Σ⅓·(x_i − c)ᵀH(x_i − c) (the first-order terms cancel), so by at most
  // ½·M·max|x_i − c|² with M the Hessian bound; |x_i − c| ≤ ⅔ of the longest xy edge.
  for (const Face& f : r.mesh.faces) {
    const Vec3 c = (r.mesh.vertices[f[0]] + r.mesh.vertices[f[1]] + r.mesh.vertices[f[2]]) / 3.0;
    double longest_xy = 0.0;
    for (int e = 0; e < 3; ++e) {
      longest_xy = std::max(longest_xy, (r.mesh.vertices[f[(e + 1) % 3]] - r.mesh.vertices[f[e]]).head<2>().norm());
    }
    const double bound = 0.5 * test::kSeabedHessianBound * std::pow(2.0 / 3.0 * longest_xy, 2) + 1e-12;
    EXPECT_LE(std::abs(c.z() - seabed_z(c.x(), c.y())), bound);
  }
  // The mesh covers the sampled square, less at most a strip of one jitter at the edge.
  double area_xy = 0.0;
  for (const Face& f : r.mesh.faces) area_xy += 0.5 * winding_normal(r.mesh, f).z();
  EXPECT_GT(area_xy, std::pow(2.0 - 2.0 * kJitter * kSpacing, 2));
  EXPECT_LT(area_xy, std::pow(2.0 + 2.0 * kJitter * kSpacing, 2));
}

TEST(DelaunayMesher, VertexNormalsFollowTheSurface) {
  const PointCloud cloud = seabed_cloud(5);
  const MeshResult r = mesh_delaunay(cloud);
  // Analytic normal (−f_x, −f_y, 1); area-weighted vertex normals of a mesh of this
  // resolution agree within a few degrees (slopes here are below 0.3).
  constexpr double kMaxAngleDeg = 3.0;
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v) {
    const Vec3& p = r.mesh.vertices[v];
    if (std::abs(p.x()) > 0.9 || std::abs(p.y()) > 0.9) continue;  // one-sided at the border
    const Vec3 n(-0.2 * std::cos(2 * p.x()) * std::cos(3 * p.y()), 0.3 * std::sin(2 * p.x()) * std::sin(3 * p.y()), 1.0);
    const double angle = std::acos(std::clamp(n.normalized().dot(r.mesh.vertex_normals[v]), -1.0, 1.0));
    EXPECT_LT(angle * 180.0 / M_PI, kMaxAngleDeg);
  }
}

TEST(DelaunayMesher, EmptyCircumcircleAgainstBruteForce) {
  // CGAL's triangulation, read back through our index mapping, must be Delaunay: no
  // input point strictly inside any face's circumcircle (xy).
  const PointCloud cloud = jittered_grid(0.0, 0.6, 0.05, 0.45, 17, [](double x, double y) { return x * y; });
  DelaunayMeshOptions options;
  options.max_edge = 100.0;  // keep every face: the whole triangulation
  const MeshResult r = mesh_delaunay(cloud, options);
  EXPECT_EQ(r.stats.dropped_long_edges, 0u);
  // Euler for a triangulated point set: faces = 2n − 2 − hull vertices.
  EXPECT_LT(r.stats.triangles, 2 * cloud.size());
  for (const Face& f : r.mesh.faces) {
    const Eigen::Vector2d a = r.mesh.vertices[f[0]].head<2>();
    const Eigen::Vector2d b = r.mesh.vertices[f[1]].head<2>();
    const Eigen::Vector2d c = r.mesh.vertices[f[2]].head<2>();
    for (const Vec3& p3 : cloud.points) {
      const Eigen::Vector2d p = p3.head<2>();
      Eigen::Matrix3d m;
      m << a.x() - p.x(), a.y() - p.y(), (a - p).squaredNorm(),
           b.x() - p.x(), b.y() - p.y(), (b - p).squaredNorm(),
           c.x() - p.x(), c.y() - p.y(), (c - p).squaredNorm();
      // Positive determinant = strictly inside (CCW face); allow rounding at 1e-12.
      EXPECT_LT(m.determinant(), 1e-12);
    }
  }
}

TEST(DelaunayMesher, ExactGridIsRobust) {
  // A perfect grid: every cell's four corners are co-circular, where inexact in-circle
  // tests fail. Exact predicates give 2 triangles per cell and none degenerate.
  PointCloud cloud;
  for (int j = 0; j < 20; ++j) {
    for (int i = 0; i < 20; ++i) cloud.points.emplace_back(0.1 * i, 0.1 * j, -2.0);
  }
  cloud.width = cloud.points.size();
  const MeshResult r = mesh_delaunay(cloud);
  EXPECT_EQ(r.stats.triangles, 2u * 19u * 19u);
  EXPECT_EQ(r.stats.dropped_degenerate, 0u);
  EXPECT_EQ(r.stats.boundary_loops, 1u);
  expect_valid_mesh(cloud, r, -Vec3::UnitZ());
}

TEST(DelaunayMesher, HoleStaysAHole) {
  constexpr double kHoleRadius = 0.3;
  PointCloud full = seabed_cloud(9);
  PointCloud cloud;
  for (const Vec3& p : full.points) {
    if (p.head<2>().norm() >= kHoleRadius) cloud.points.push_back(p);
  }
  cloud.width = cloud.points.size();
  const MeshResult r = mesh_delaunay(cloud);
  expect_valid_mesh(cloud, r, -Vec3::UnitZ());
  EXPECT_EQ(r.stats.boundary_loops, 2u);  // outer border + the hole
  EXPECT_EQ(count_boundary_loops(r.mesh, build_topology(r.mesh)), 2u);
  EXPECT_GT(r.stats.dropped_long_edges, 0u);
  for (const Face& f : r.mesh.faces) {
    // Faces reach into the disc by chords between rim points, by about one spacing at
    // most (the local rule keeps edges up to 5 × the rim's local spacing) ...
    const Vec3 c = (r.mesh.vertices[f[0]] + r.mesh.vertices[f[1]] + r.mesh.vertices[f[2]]) / 3.0;
    EXPECT_GE(c.head<2>().norm(), kHoleRadius - kSpacing);
    // ... and no edge crosses it: a chord of length L between points on or outside the
    // circle keeps sqrt(R² − L²/4) from the centre.
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector2d a = r.mesh.vertices[f[e]].head<2>();
      const Eigen::Vector2d b = r.mesh.vertices[f[(e + 1) % 3]].head<2>();
      const double t = std::clamp(-a.dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      const double dist = (a + t * (b - a)).norm();
      const double length = (b - a).norm();
      ASSERT_LT(length, 2.0 * kHoleRadius);
      EXPECT_GE(dist, std::sqrt(kHoleRadius * kHoleRadius - length * length / 4.0) - 1e-12);
    }
  }
}

TEST(DelaunayMesher, PipeOnSeabed) {
  // A pipe of radius 0.15 along y lying on the flat bottom z = −2, seen from above: the
  // upper half-cylinder and the bottom beside it.
  constexpr double kRadius = 0.15;
  const double axis_z = -2.0 + kRadius;
  auto height = [&](double x, double) {
    return std::abs(x) < kRadius ? axis_z + std::sqrt(kRadius * kRadius - x * x) : -2.0;
  };
  const PointCloud cloud = jittered_grid(-0.6, 0.6, 0.01, 0.3, 21, height);
  const MeshResult r = mesh_delaunay(cloud);
  expect_valid_mesh(cloud, r, -Vec3::UnitZ());
  EXPECT_GT(r.stats.triangles, cloud.size());
  // On the pipe top (away from its flanks), vertex normals are radial from the axis.
  constexpr double kMaxAngleDeg = 5.0;
  std::size_t checked = 0;
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v) {
    const Vec3& p = r.mesh.vertices[v];
    if (std::abs(p.x()) > 0.1 || std::abs(p.y()) > 0.55) continue;
    const Vec3 radial = Vec3(p.x(), 0.0, p.z() - axis_z).normalized();
    EXPECT_LT(std::acos(std::min(1.0, radial.dot(r.mesh.vertex_normals[v]))) * 180.0 / M_PI, kMaxAngleDeg);
    ++checked;
  }
  EXPECT_GT(checked, 1000u);
}

std::set<std::array<std::uint32_t, 3>> face_set(const MeshResult& r) {
  std::set<std::array<std::uint32_t, 3>> faces;
  for (const Face& f : r.mesh.faces) {
    std::array<std::uint32_t, 3> s{r.source_index[f[0]], r.source_index[f[1]], r.source_index[f[2]]};
    std::rotate(s.begin(), std::min_element(s.begin(), s.end()), s.end());  // keeps the winding
    faces.insert(s);
  }
  return faces;
}

TEST(DelaunayMesher, ArbitraryViewDirection) {
  // The seabed seen from above, then the same scene rotated: meshing along the rotated
  // view gives the same triangles (by input index, same winding) facing the new view,
  // with a given max edge. The local rule counts density in a grid aligned with the
  // projection plane's axes, which turn with the view: there a sliver of the hull at the
  // limit may go either way.
  const PointCloud cloud = seabed_cloud(13);
  const Mat3 R = (Eigen::AngleAxisd(0.7, Vec3(1, 2, 0.5).normalized())).toRotationMatrix();
  PointCloud rotated = cloud;
  for (Vec3& p : rotated.points) p = R * p;
  for (const bool local_rule : {false, true}) {
    DelaunayMeshOptions options;
    if (!local_rule) options.max_edge = 2.2 * kSpacing;
    const MeshResult reference = mesh_delaunay(cloud, options);
    options.view_V = R * Vec3(0, 0, -3);  // length does not matter
    const MeshResult r = mesh_delaunay(rotated, options);
    expect_valid_mesh(rotated, r, options.view_V.normalized());
    const auto faces = face_set(r), expected = face_set(reference);
    if (!local_rule) {
      EXPECT_GT(reference.stats.dropped_long_edges, 0u);
      EXPECT_EQ(faces, expected);
      continue;
    }
    std::vector<std::array<std::uint32_t, 3>> differ;
    std::set_symmetric_difference(faces.begin(), faces.end(), expected.begin(), expected.end(), std::back_inserter(differ));
    // Only the hull's slivers, along the border of the square: inside, every triangle
    // is far from the limit.
    for (const auto& f : differ) {
      double to_border = INFINITY;
      for (const std::uint32_t v : f) {
        const Vec3& p = cloud.points[v];
        to_border = std::min({to_border, 1.0 - std::abs(p.x()), 1.0 - std::abs(p.y())});
      }
      EXPECT_LT(to_border, 2.0 * kSpacing);
    }
    EXPECT_LT(static_cast<double>(differ.size()), 0.01 * static_cast<double>(expected.size()));
    EXPECT_EQ(r.stats.boundary_loops, 1u);
  }
}

TEST(DelaunayMesher, CameraFrameLooksAlongPlusZ) {
  // A camera optical frame: z forward; a wall 1.5 m in front. Outward normals face −z.
  PointCloud cloud = jittered_grid(-0.5, 0.5, 0.02, 0.3, 23, [](double x, double y) { return 1.5 + 0.1 * x * y; });
  DelaunayMeshOptions options;
  options.view_V = Vec3::UnitZ();
  const MeshResult r = mesh_delaunay(cloud, options);
  expect_valid_mesh(cloud, r, Vec3::UnitZ());
}

TEST(DelaunayMesher, InvalidAndDuplicatePointsAreDropped) {
  PointCloud cloud = seabed_cloud();
  const std::size_t n = cloud.size();
  cloud.points.push_back(cloud.points[10]);                     // same position twice
  cloud.points.push_back(cloud.points[20] + Vec3(0, 0, 0.01));  // same xy, another z
  cloud.points.push_back(Vec3(std::nan(""), 0, 0));
  cloud.width = cloud.points.size();
  const MeshResult r = mesh_delaunay(cloud);
  EXPECT_EQ(r.stats.points_in, n + 3);
  EXPECT_EQ(r.stats.points_invalid, 1u);
  EXPECT_EQ(r.stats.points_used, n);
  EXPECT_EQ(r.stats.points_dropped, 3u);
  expect_valid_mesh(cloud, r, -Vec3::UnitZ());
}

TEST(DelaunayMesher, SameProjectionKeepsTheLastPoint) {
  // Points with the same xy: the last in the cloud is the vertex (its height, its index).
  PointCloud cloud = seabed_cloud();
  const std::size_t n = cloud.size();
  cloud.points.push_back(cloud.points[20] + Vec3(0, 0, 0.01));
  cloud.points.push_back(cloud.points[20] + Vec3(0, 0, 0.02));
  cloud.points.push_back(cloud.points[0] + Vec3(0, 0, 0.03));  // at a corner of the grid
  cloud.width = cloud.points.size();
  const MeshResult r = mesh_delaunay(cloud);
  expect_valid_mesh(cloud, r, -Vec3::UnitZ());
  EXPECT_EQ(r.stats.points_used, n);
  const std::set<std::uint32_t> sources(r.source_index.begin(), r.source_index.end());
  EXPECT_EQ(sources.count(20), 0u);
  EXPECT_EQ(sources.count(static_cast<std::uint32_t>(n)), 0u);
  EXPECT_EQ(sources.count(static_cast<std::uint32_t>(n + 1)), 1u);
  EXPECT_EQ(sources.count(0), 0u);
  EXPECT_EQ(sources.count(static_cast<std::uint32_t>(n + 2)), 1u);
}

TEST(DelaunayMesher, AllFacesKeptAreCgalsDelaunayTriangulation) {
  // With no face dropped, the mesh is the Delaunay triangulation of the projected points
  // (unique for these points in general position): CGAL's, by source index and winding.
  const PointCloud cloud = jittered_grid(-1.0, 1.0, 0.04, 0.45, 29, [](double x, double y) { return 0.2 * x * y; });
  DelaunayMeshOptions options;
  options.max_edge = 100.0;
  const MeshResult r = mesh_delaunay(cloud, options);
  EXPECT_EQ(r.stats.dropped_long_edges, 0u);
  EXPECT_EQ(r.stats.dropped_degenerate, 0u);
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
  using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, CGAL::Triangulation_data_structure_2<Vb>>;
  std::vector<std::pair<Kernel::Point_2, std::uint32_t>> input;
  for (std::uint32_t i = 0; i < cloud.size(); ++i) input.emplace_back(Kernel::Point_2(cloud.points[i].x(), cloud.points[i].y()), i);
  const Delaunay dt(input.begin(), input.end());
  std::set<std::array<std::uint32_t, 3>> expected;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    std::array<std::uint32_t, 3> s{f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
    std::rotate(s.begin(), std::min_element(s.begin(), s.end()), s.end());  // CGAL's faces are CCW too
    expected.insert(s);
  }
  EXPECT_EQ(face_set(r), expected);
  EXPECT_EQ(r.stats.boundary_loops, 1u);
}

// The topology made from the triangulation is build_topology's on the mesh, face by face
// and edge by edge: on a seabed, with a hole (faces dropped inside the triangulation) and
// with duplicate points; not asked for, there is none.
TEST(DelaunayMesher, TopologyFromTheTriangulationIsBuildTopologys) {
  constexpr double kHoleRadius = 0.3;
  PointCloud holed;
  for (const Vec3& p : seabed_cloud(9).points) {
    if (p.head<2>().norm() >= kHoleRadius) holed.points.push_back(p);
  }
  holed.points.push_back(holed.points[10]);
  holed.points.push_back(holed.points[20] + Vec3(0, 0, 0.01));
  holed.width = holed.points.size();
  DelaunayMeshOptions options;
  const MeshResult plain = mesh_delaunay(holed, options);
  EXPECT_FALSE(plain.topology);
  options.compute_topology = true;
  options.compute_vertex_normals = false;  // the same mesh without them
  const MeshResult bare = mesh_delaunay(holed, options);
  EXPECT_EQ(bare.mesh.vertices, plain.mesh.vertices);
  EXPECT_EQ(bare.mesh.faces, plain.mesh.faces);
  EXPECT_EQ(plain.mesh.vertex_normals.size(), plain.mesh.vertices.size());
  EXPECT_TRUE(bare.mesh.vertex_normals.empty());
  for (const PointCloud& cloud : {seabed_cloud(), holed}) {
    const MeshResult r = mesh_delaunay(cloud, options);
    ASSERT_TRUE(r.topology);
    const MeshTopology expected = build_topology(r.mesh);
    ASSERT_EQ(r.topology->neighbour.size(), r.mesh.faces.size());
    std::size_t borders = 0;
    for (std::size_t f = 0; f < r.mesh.faces.size(); ++f) {
      ASSERT_EQ(r.topology->neighbour[f], expected.neighbour[f]) << f;
      borders += std::count(expected.neighbour[f].begin(), expected.neighbour[f].end(), kNoFace);
    }
    EXPECT_GT(borders, 0u);
  }
}

// min_separation is a lower bound on the distance between any two vertices (brute force
// over every pair), and within rounding of the least distance in projection between any
// two of the points triangulated (the nearest pair is joined by an edge); with two points
// 1e-10 apart in xy it falls below the weld's tolerance, and a weld above it merges nothing.
TEST(DelaunayMesher, MinSeparationBoundsTheClosestPair) {
  const auto closest = [](const std::vector<Vec3>& v, int dims) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < v.size(); ++i)
      for (std::size_t j = i + 1; j < v.size(); ++j) best = std::min(best, (v[i] - v[j]).head(dims).norm());
    return best;
  };
  PointCloud near_pair = seabed_cloud(5);
  near_pair.points.push_back(near_pair.points[40] + Vec3(1e-10, 0.0, 0.0));
  near_pair.width = near_pair.points.size();
  for (const PointCloud& cloud : {seabed_cloud(5), near_pair}) {
    const MeshResult r = mesh_delaunay(cloud);
    ASSERT_EQ(r.stats.points_used, cloud.size());  // every point is a vertex
    EXPECT_GT(r.min_separation, 0.0);
    EXPECT_LE(r.min_separation, closest(r.mesh.vertices, 3));
    EXPECT_GE(r.min_separation, closest(cloud.points, 2) * (1.0 - 1e-6));
    TriangleMesh welded = r.mesh;
    EXPECT_EQ(weld_vertices(welded, 0.999 * r.min_separation), 0u);
    EXPECT_EQ(welded.vertices, r.mesh.vertices);
  }
  EXPECT_LT(mesh_delaunay(near_pair).min_separation, 1e-9);
  // another view: not known
  DelaunayMeshOptions tilted;
  tilted.view_V = Vec3(0.3, 0.0, -1.0);
  EXPECT_EQ(mesh_delaunay(seabed_cloud(5), tilted).min_separation, 0.0);
}

TEST(DelaunayMesher, ExplicitMaxEdge) {
  const PointCloud cloud = seabed_cloud();
  DelaunayMeshOptions options;
  options.max_edge = 0.06;
  const MeshResult r = mesh_delaunay(cloud, options);
  EXPECT_EQ(r.stats.max_edge, 0.06);
  EXPECT_GT(r.stats.dropped_long_edges, 0u);
  for (const Face& f : r.mesh.faces) EXPECT_LE(test::longest_edge(r.mesh, f), 0.06);
  options.max_edge = 1e-4;
  EXPECT_THROW(mesh_delaunay(cloud, options), ProcessingError);
}

TEST(DelaunayMesher, BadInput) {
  const PointCloud cloud = seabed_cloud();
  DelaunayMeshOptions options;
  options.max_edge = -1.0;
  try {
    mesh_delaunay(cloud, options);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--max-edge: must be > 0, got -1");
  }
  options.max_edge = 0.0;
  EXPECT_THROW(mesh_delaunay(cloud, options), InputError);
  options.max_edge = std::nan("");
  EXPECT_THROW(mesh_delaunay(cloud, options), InputError);
  options = {};
  options.spacing_factor = -2.0;
  EXPECT_THROW(mesh_delaunay(cloud, options), InputError);
  options = {};
  options.view_V = Vec3::Zero();
  EXPECT_THROW(mesh_delaunay(cloud, options), InputError);

  PointCloud two;
  two.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(std::nan(""), 0, 0)};
  two.width = 3;
  EXPECT_THROW(mesh_delaunay(two), ProcessingError);
  EXPECT_THROW(mesh_delaunay(PointCloud{}), ProcessingError);

  PointCloud line;
  for (int i = 0; i < 50; ++i) line.points.emplace_back(0.1 * i, 0.05 * i, std::sin(i));  // collinear in xy
  line.width = line.size();
  try {
    mesh_delaunay(line);
    FAIL() << "no throw";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos);
  }
}

}  // namespace
}  // namespace aimpath::surface
