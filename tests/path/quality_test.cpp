#include "aimpath/path/quality.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/path/surface_model.hpp"
#include "mesh_builders.hpp"

namespace aimpath::path {
namespace {

using testing::CylinderSpec;
using testing::GridSpec;
using testing::concatenate;
using testing::cylinder_mesh;
using testing::grid_mesh;

// Closest-point arithmetic on O(1) coordinates.
constexpr double kExact = 1e-12;

// Brute-force reference: distance to the nearest triangle by a loop over every face.
double brute_force_distance(const TriangleMesh& mesh, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Face& f : mesh.faces) {
    const Vec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    // closest point by projection onto the plane, else onto the three edges
    const Vec3 n = (b - a).cross(c - a);
    if (n.squaredNorm() == 0.0) continue;
    const Vec3 q = p - n.dot(p - a) / n.squaredNorm() * n;
    const double w0 = (b - q).cross(c - q).dot(n), w1 = (c - q).cross(a - q).dot(n),
                 w2 = (a - q).cross(b - q).dot(n);
    if (w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) best = std::min(best, (p - q).norm());
    for (const auto& [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const double t = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (p - (u + t * (v - u))).norm());
    }
  }
  return best;
}

// A pipe lying on a seabed: two separate components, as a scan of one meshes.
TriangleMesh pipe_on_seabed() {
  GridSpec g;
  g.x0 = -1.0, g.x1 = 1.0, g.y0 = -1.0, g.y1 = 1.0, g.nx = 20, g.ny = 20;
  CylinderSpec c;
  c.radius = 0.3, c.x = 0.0, c.z = 0.3, c.y0 = -0.8, c.y1 = 0.8, c.around = 32, c.along = 8;
  return concatenate(grid_mesh(g, [](double, double) { return 0.0; }), cylinder_mesh(c));
}

Trajectory trajectory_through(const std::vector<Vec3>& points, bool bridge) {
  Trajectory t;
  t.mode = Mode::kTransect;
  for (const Vec3& p : points) {
    TrajectoryPoint pt;
    pt.p = p;
    pt.a = -Vec3::UnitZ();
    pt.bridge = bridge;
    t.points.push_back(pt);
  }
  return t;
}

TEST(Quality, DistanceIsToTheNearestTriangleOfAnyComponent) {
  const TriangleMesh raw = pipe_on_seabed();
  const MeshSurface surface(raw, MeshSurfaceOptions{.estimate_normals = false});
  // Beside the pipe, over the seabed: straight down is the seabed (0.3 m), the pipe's flank
  // is 5 cm away. Every seed of a local search lies on the seabed.
  const Vec3 beside(0.35, 0.0, 0.3);
  const auto report = evaluate_quality(surface, trajectory_through({beside}, false));
  ASSERT_EQ(report.distance.size(), 1u);
  EXPECT_NEAR(report.distance[0], brute_force_distance(raw, beside), kExact);
  EXPECT_LT(report.distance[0], 0.06);
}

TEST(Quality, MatchesTheBruteForceReferenceEverywhere) {
  const TriangleMesh raw = pipe_on_seabed();
  const MeshSurface surface(raw, MeshSurfaceOptions{.estimate_normals = false});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-1.5, 1.5), z(-0.5, 1.2);
  std::vector<Vec3> points;
  for (int i = 0; i < 300; ++i) points.emplace_back(xy(rng), xy(rng), z(rng));
  const auto report = evaluate_quality(surface, trajectory_through(points, false));
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(report.distance[i], brute_force_distance(raw, points[i]), kExact) << "point " << i;
  }
}

TEST(Quality, BridgePointsAreSummarisedApart) {
  const TriangleMesh raw = pipe_on_seabed();
  const MeshSurface surface(raw, MeshSurfaceOptions{.estimate_normals = false});
  // on the seabed, then a straight bridge up to the pipe's crown
  Trajectory t = trajectory_through({Vec3(-0.9, 0.0, 0.0), Vec3(-0.6, 0.0, 0.0)}, false);
  const Trajectory bridge =
      trajectory_through({Vec3(-0.5, 0.0, 0.15), Vec3(-0.4, 0.0, 0.3), Vec3(-0.3, 0.0, 0.45)}, true);
  t.points.insert(t.points.end(), bridge.points.begin(), bridge.points.end());
  const auto report = evaluate_quality(surface, t);
  ASSERT_EQ(report.distance.size(), 5u);
  EXPECT_EQ(report.bridge_points, 3u);
  EXPECT_NEAR(report.max_distance, 0.0, kExact);
  EXPECT_NEAR(report.max_angle_deg, 0.0, 1e-9);
  double bridge_max = 0.0;
  for (std::size_t i = 2; i < 5; ++i) {
    EXPECT_NEAR(report.distance[i], brute_force_distance(raw, t.points[i].p), kExact);
    bridge_max = std::max(bridge_max, report.distance[i]);
  }
  EXPECT_NEAR(report.bridge_max_distance, bridge_max, kExact);
  EXPECT_GT(report.bridge_max_distance, 0.05);
}

TEST(Quality, APathOnTheSmoothedModelIsJudgedAgainstTheScanAsMeasured) {
  GridSpec g;
  g.nx = 30, g.ny = 30;
  TriangleMesh raw = grid_mesh(g, [](double, double) { return 0.0; });
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.004);  // 4 mm, a sonar's
  for (Vec3& v : raw.vertices) v.z() += noise(rng);
  const MeshSurface surface(raw, mesh_surface_options_for(Orientation::kSurface));
  ASSERT_EQ(surface.measured_vertices.size(), surface.mesh.vertices.size());
  ASSERT_GT(surface.measured_shift, 0.0);
  // the path on the smoothed vertices: 0 from the model, not from the scan
  std::vector<Vec3> points;
  for (std::size_t v = 0; v < surface.mesh.vertices.size(); v += 37) points.push_back(surface.mesh.vertices[v]);
  const auto report = evaluate_quality(surface, trajectory_through(points, false), 0.0, Orientation::kSurface);
  double max_reference = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double reference = brute_force_distance(raw, points[i]);
    EXPECT_NEAR(report.distance[i], reference, kExact) << "point " << i;
    max_reference = std::max(max_reference, reference);
  }
  EXPECT_GT(report.max_distance, 0.001);  // the noise shows
  EXPECT_NEAR(report.max_distance, max_reference, kExact);
}

TEST(Quality, PlaneDistanceCountsTheStandoff) {
  const Plane plane{-Vec3::UnitZ(), 2.0};  // z = -2
  const auto report = evaluate_quality(plane, trajectory_through({Vec3(0, 0, -1.99)}, false), 0.01);
  ASSERT_EQ(report.distance.size(), 1u);
  EXPECT_NEAR(report.distance[0], 0.0, kExact);
  EXPECT_THROW(evaluate_quality(plane, trajectory_through({}, false), std::nan("")), InputError);
}

}  // namespace
}  // namespace aimpath::path
