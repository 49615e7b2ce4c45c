// Holes in the Delaunay mesher's output come from the sampling density around each edge
// (DelaunayMeshOptions::spacing_factor): a uniformly random sampling with no gap is one
// surface with one border; a disc with no samples stays a hole of its size; a dense
// region beside a sparse one is one surface.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "aimpath/surface/delaunay_mesher.hpp"
#include "aimpath/surface/topology.hpp"
#include "mesh_test_util.hpp"

namespace aimpath::surface {
namespace {

using test::random_field;
using test::seabed_z;
using test::winding_normal;

// 160,000 points uniformly at random over 4 m × 4 m of the seabed: spacing h = 1 cm. One
// length for the whole cloud (3 × the median edge) read 194 holes in it; with 5 mm (half a
// spacing) of height noise it is still one surface.
constexpr double kHalf = 2.0;
constexpr std::size_t kPoints = 160'000;
const double kH = 2.0 * kHalf / std::sqrt(static_cast<double>(kPoints));

PointCloud field(std::uint32_t seed, double noise_sigma, const std::function<bool(double, double)>& keep = {}) {
  std::mt19937 rng(seed + 1000);
  std::normal_distribution<double> noise(0.0, 1.0);
  return random_field(-kHalf, kHalf, -kHalf, kHalf, kPoints, seed,
                      [&](double x, double y) { return seabed_z(x, y) + noise_sigma * noise(rng); }, keep);
}

double area_xy(const MeshResult& r) {
  double area = 0.0;
  for (const Face& f : r.mesh.faces) area += 0.5 * winding_normal(r.mesh, f).z();
  return area;
}

// Distance in xy from c to the triangle f (0 when c is inside).
double distance_xy(const TriangleMesh& mesh, const Face& f, const Eigen::Vector2d& c) {
  std::array<Eigen::Vector2d, 3> p;
  for (int k = 0; k < 3; ++k) p[k] = mesh.vertices[f[k]].head<2>();
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
  bool inside = true;
  double best = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d& a = p[k];
    const Eigen::Vector2d& b = p[(k + 1) % 3];
    inside = inside && cross(b - a, c - a) >= 0.0;  // faces are CCW seen from above
    const double t = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - c).norm());
  }
  return inside ? 0.0 : best;
}

TEST(DelaunayHoles, RandomSamplingWithoutGapsIsOneSurface) {
  for (const double noise : {0.0, 0.005}) {
    SCOPED_TRACE(noise);
    const PointCloud cloud = field(41, noise);
    const MeshResult r = mesh_delaunay(cloud);
    EXPECT_EQ(r.stats.boundary_loops, 1u);
    EXPECT_EQ(count_boundary_loops(r.mesh, build_topology(r.mesh)), 1u);
    EXPECT_EQ(r.stats.max_edge, 0.0);  // no global length
    EXPECT_EQ(r.stats.spacing_factor, 5.0);
    EXPECT_EQ(r.stats.points_used, cloud.size());
    // The mesh covers the square but for a strip of a few spacings along the border (the
    // hull's slivers).
    EXPECT_GT(area_xy(r), std::pow(2.0 * kHalf - 6.0 * kH, 2));
    EXPECT_LE(area_xy(r), std::pow(2.0 * kHalf, 2));
  }
}

TEST(DelaunayHoles, DiscsWithoutSamplesStayHolesOfTheirSize) {
  struct Disc {
    Eigen::Vector2d centre;
    double radius;
  };
  const std::vector<Disc> discs = {{{-1.0, -1.0}, 6 * kH}, {{1.0, 0.5}, 8 * kH}, {{-0.5, 1.2}, 12 * kH}};
  auto outside_discs = [&](double x, double y) {
    for (const Disc& d : discs) {
      if ((Eigen::Vector2d(x, y) - d.centre).norm() < d.radius) return false;
    }
    return true;
  };
  const PointCloud cloud = field(43, 0.0, outside_discs);
  const MeshResult r = mesh_delaunay(cloud);
  EXPECT_EQ(r.stats.boundary_loops, 1u + discs.size());
  EXPECT_EQ(count_boundary_loops(r.mesh, build_topology(r.mesh)), 1u + discs.size());
  for (const Disc& d : discs) {
    // No face reaches into the disc by more than 1.5 spacings (a chord between two rim
    // points cuts in by its sagitta), none covers the centre ...
    std::vector<Face> near;  // faces with a corner within R + 10 h
    for (const Face& f : r.mesh.faces) {
      if ((r.mesh.vertices[f[0]].head<2>() - d.centre).norm() < d.radius + 10 * kH) near.push_back(f);
    }
    double nearest = INFINITY;
    for (const Face& f : near) nearest = std::min(nearest, distance_xy(r.mesh, f, d.centre));
    EXPECT_GT(nearest, d.radius - 1.5 * kH) << "disc at " << d.centre.transpose();
    // ... and the mesh is whole from one spacing outside the disc on: every point of the
    // circle of radius R + h is on a face.
    for (int k = 0; k < 360; ++k) {
      const double a = k * M_PI / 180.0;
      const Eigen::Vector2d q = d.centre + (d.radius + kH) * Eigen::Vector2d(std::cos(a), std::sin(a));
      bool covered = false;
      for (const Face& f : near) {
        if (distance_xy(r.mesh, f, q) == 0.0) {
          covered = true;
          break;
        }
      }
      EXPECT_TRUE(covered) << "disc at " << d.centre.transpose() << ", angle " << k << " deg";
    }
  }
}

TEST(DelaunayHoles, DenseBesideSparseIsOneSurface) {
  // Spacing 0.5 cm on the left half, 2 cm on the right (4 : 1, 16 : 1 in density). One
  // length for the whole cloud read 583 holes in the sparse half.
  constexpr double kDense = 0.005, kSparse = 0.02;
  PointCloud cloud = random_field(-1.0, 0.0, -1.0, 1.0, static_cast<std::size_t>(2.0 / (kDense * kDense)), 47, seabed_z);
  const PointCloud sparse = random_field(0.0, 1.0, -1.0, 1.0, static_cast<std::size_t>(2.0 / (kSparse * kSparse)), 53, seabed_z);
  cloud.points.insert(cloud.points.end(), sparse.points.begin(), sparse.points.end());
  cloud.width = cloud.points.size();
  const MeshResult r = mesh_delaunay(cloud);
  EXPECT_EQ(r.stats.boundary_loops, 1u);
  EXPECT_EQ(r.stats.points_used, cloud.size());
  // Whole but for a strip of a few sparse spacings along the border.
  EXPECT_GT(area_xy(r), (2.0 - 6.0 * kSparse) * (2.0 - 6.0 * kSparse));
}

TEST(DelaunayHoles, GivenMaxEdgeReplacesTheLocalRule) {
  const PointCloud cloud = random_field(-0.5, 0.5, -0.5, 0.5, 10'000, 59, seabed_z);
  DelaunayMeshOptions options;
  options.max_edge = 1.2 * kH;
  const MeshResult r = mesh_delaunay(cloud, options);
  EXPECT_EQ(r.stats.max_edge, 1.2 * kH);
  EXPECT_EQ(r.stats.spacing_factor, 0.0);
  EXPECT_GT(r.stats.boundary_loops, 10u);  // a random sampling has longer edges than that
  for (const Face& f : r.mesh.faces) EXPECT_LE(test::longest_edge(r.mesh, f), 1.2 * kH);
}

}  // namespace
}  // namespace aimpath::surface
