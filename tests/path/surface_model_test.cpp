#include "aimpath/path/surface_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "aimpath/core/error.hpp"
#include "mesh_builders.hpp"

namespace aimpath::path {
namespace {

using testing::CylinderSpec;
using testing::GridSpec;

// Normals are built from exact grid or trigonometric coordinates: rounding only.
constexpr double kNormalTol = 1e-12;

TEST(MeshSurface, OrientsAClockwiseSheetUpwards) {
  GridSpec g;
  g.clockwise = true;
  const auto surface = make_mesh_surface(testing::grid_mesh(g, [](double x, double) { return 0.5 * x; }));
  const Vec3 expected = Vec3(-0.5, 0.0, 1.0).normalized();
  ASSERT_EQ(surface->face_normals.size(), surface->mesh.num_faces());
  EXPECT_EQ(surface->faces_flipped, surface->mesh.num_faces());
  for (const Vec3& n : surface->face_normals) EXPECT_LT((n - expected).norm(), kNormalTol);
  for (const Vec3& n : surface->mesh.vertex_normals) EXPECT_LT((n - expected).norm(), kNormalTol);
}

TEST(MeshSurface, OrientsAClosedPipeOutwards) {
  CylinderSpec c;
  c.inward = true;
  const auto surface = make_mesh_surface(testing::cylinder_mesh(c));
  EXPECT_EQ(surface->faces_flipped, surface->mesh.num_faces());
  for (std::size_t f = 0; f < surface->mesh.num_faces(); ++f) {
    Vec3 centroid = Vec3::Zero();
    for (auto v : surface->mesh.faces[f]) centroid += surface->mesh.vertices[v] / 3.0;
    const Vec3 from_axis = centroid - Vec3(c.x, centroid.y(), c.z);
    const bool cap = std::abs(std::abs(surface->face_normals[f].y()) - 1.0) < kNormalTol;
    const Vec3 out = cap ? Vec3(0.0, centroid.y() > 0 ? 1.0 : -1.0, 0.0) : from_axis;
    EXPECT_GT(surface->face_normals[f].dot(out), 0.0) << "face " << f;
  }
}

TEST(MeshSurface, MixedWindingIsMadeConsistent) {
  TriangleMesh mesh = testing::grid_mesh(GridSpec{}, [](double, double) { return 0.0; });
  for (std::size_t f = 0; f < mesh.faces.size(); f += 3) std::swap(mesh.faces[f][1], mesh.faces[f][2]);
  const auto surface = make_mesh_surface(mesh);
  for (const Vec3& n : surface->face_normals) EXPECT_LT((n - Vec3::UnitZ()).norm(), kNormalTol);
}

TEST(MeshSurface, WeldsAndDropsDegenerateFaces) {
  TriangleMesh mesh;
  // two triangles of a square with their own copies of the shared vertices
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 2, 2}};
  mesh.faces = {{0, 1, 2}, {3, 4, 5}, {0, 1, 1}, {0, 3, 4}, {6, 6, 6}};
  const auto surface = make_mesh_surface(mesh);
  EXPECT_EQ(surface->mesh.num_faces(), 2u);
  EXPECT_EQ(surface->mesh.num_vertices(), 4u);  // welded, unused vertex dropped
  EXPECT_EQ(surface->faces_dropped, 3u);
  // the welded edge links the two faces
  int links = 0;
  for (const auto& nb : surface->topology.neighbour) {
    for (auto g : nb) links += g != surface::kNoFace;
  }
  EXPECT_EQ(links, 2);
}

TEST(MeshSurface, RejectsBadInput) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 3}};
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
  mesh.faces = {{0, 1, 1}};
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
  mesh.faces.clear();
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
  mesh.vertices[2] = Vec3(0.0, NAN, 0.0);
  mesh.faces = {{0, 1, 2}};
  EXPECT_THROW(make_mesh_surface(mesh), InputError);
}

TEST(MeshSurface, TopmostAndBottommostOnAPipe) {
  CylinderSpec c;
  c.around = 64;
  const auto surface = make_mesh_surface(testing::cylinder_mesh(c));
  // facets lie inside the circle by at most r(1 − cos(π/around))
  const double sagitta = c.radius * (1.0 - std::cos(std::numbers::pi / c.around));
  for (double x : {-0.4, -0.1, 0.0, 0.25}) {
    const auto top = topmost_hit(*surface, x, 0.1);
    const auto bottom = bottommost_hit(*surface, x, 0.1);
    ASSERT_TRUE(top && bottom) << x;
    const double h = std::sqrt(c.radius * c.radius - x * x);
    // radially at most the sagitta, vertically that over the normal's z = h / r
    const double tol = sagitta * c.radius / h + 1e-12;
    EXPECT_NEAR(top->point.z(), c.z + h, tol);
    EXPECT_NEAR(bottom->point.z(), c.z - h, tol);
    EXPECT_GT(surface->face_normals[top->triangle].z(), 0.0);
    EXPECT_LT(surface->face_normals[bottom->triangle].z(), 0.0);
  }
  EXPECT_FALSE(topmost_hit(*surface, 0.6, 0.0));
  EXPECT_FALSE(topmost_hit(*surface, 0.0, 1.6));
  EXPECT_FALSE(topmost_hit(*surface, NAN, 0.0));
}

// topmost_hit/bottommost_hit go through the vertical grid; the BVH gives the same hit for
// the same ray, bit for bit, on a pipe lying on a seabed (two surfaces over the pipe).
TEST(MeshSurface, VerticalHitsEqualTheBvhs) {
  CylinderSpec c;
  c.around = 48;
  GridSpec g;
  g.x0 = g.y0 = -1.2;
  g.x1 = g.y1 = 1.2;
  g.nx = g.ny = 30;
  const auto surface = make_mesh_surface(testing::concatenate(
      testing::grid_mesh(g, [](double x, double y) { return -0.5 + 0.05 * std::sin(3 * x + y); }),
      testing::cylinder_mesh(c)));
  const double above = surface->bounds.max().z() + 1.0 + surface->bounds.sizes().maxCoeff();
  int hits = 0;
  for (int i = 0; i <= 60; ++i) {
    for (int j = 0; j <= 60; ++j) {
      const double x = -1.2 + 0.04 * i, y = -1.2 + 0.04 * j;
      raycast::Ray ray;
      ray.origin = Vec3(x, y, above);
      ray.direction = -Vec3::UnitZ();
      const auto expected = surface->bvh.first_hit(ray);
      const auto got = topmost_hit(*surface, x, y);
      ASSERT_EQ(got.has_value(), expected.has_value()) << x << ", " << y;
      if (!got) continue;
      ++hits;
      EXPECT_EQ(got->triangle, expected->triangle);
      EXPECT_EQ(got->point, expected->point);
    }
  }
  EXPECT_GT(hits, 1000);
}

TEST(MeshSurface, SmoothNormalInterpolatesVertexNormals) {
  CylinderSpec c;
  c.closed = false;
  const auto surface = make_mesh_surface(testing::cylinder_mesh(c));
  const auto hit = topmost_hit(*surface, 0.1, 0.2);
  ASSERT_TRUE(hit);
  const Vec3 face = outward_normal(*surface, *hit, Orientation::kFace);
  const Vec3 smooth = outward_normal(*surface, *hit, Orientation::kSmooth);
  const Vec3 smooth_p = outward_normal(*surface, hit->triangle, hit->point, Orientation::kSmooth);
  EXPECT_LT((face - surface->face_normals[hit->triangle]).norm(), kNormalTol);
  EXPECT_NEAR(smooth.norm(), 1.0, kNormalTol);
  EXPECT_LT((smooth - smooth_p).norm(), 1e-9);
  // smooth follows the circle: closer to the radial direction than the facet normal
  const Vec3 radial = Vec3(hit->point.x() - c.x, 0.0, hit->point.z() - c.z).normalized();
  EXPECT_LT((smooth - radial).norm(), (face - radial).norm() + 1e-12);
  EXPECT_LT((smooth - radial).norm(), 0.02);  // ~ facet angle / 2 · (1 − weight) at most
}

}  // namespace
}  // namespace aimpath::path
