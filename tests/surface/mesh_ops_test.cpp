#include "aimpath/surface/mesh_ops.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "aimpath/core/error.hpp"

namespace aimpath::surface {
namespace {

// Rounding in the normals of unit-sized triangles.
constexpr double kNormalTol = 1e-12;

TEST(MeshOps, DegenerateTrianglePredicate) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_FALSE(is_degenerate_triangle(a, b, c));
  EXPECT_TRUE(is_degenerate_triangle(a, b, Vec3(2, 0, 0)));  // collinear
  EXPECT_TRUE(is_degenerate_triangle(a, a, c));              // repeated position
  EXPECT_TRUE(is_degenerate_triangle(a, b, Vec3(std::nan(""), 0, 0)));
  EXPECT_TRUE(is_degenerate_triangle(a, b, Vec3(INFINITY, 0, 0)));
  // A thin but real sliver (height 1e-6 of its length) is kept.
  EXPECT_FALSE(is_degenerate_triangle(a, b, Vec3(0.5, 1e-6, 0)));
  // Tiny but well-shaped triangles are kept: the test is relative to the edge length.
  EXPECT_FALSE(is_degenerate_triangle(a, b * 1e-9, c * 1e-9));
}

TEST(MeshOps, RemoveDegenerateFacesCountsEachKind) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(2, 0, 0), Vec3(std::nan(""), 0, 0)};
  mesh.faces = {{0, 1, 2}, {0, 0, 2}, {0, 1, 3}, {0, 1, 4}, {0, 1, 7}, {2, 1, 0}};
  EXPECT_EQ(remove_degenerate_faces(mesh), 4u);
  ASSERT_EQ(mesh.faces.size(), 2u);
  EXPECT_EQ(mesh.faces[0], (Face{0, 1, 2}));
  EXPECT_EQ(mesh.faces[1], (Face{2, 1, 0}));
}

TEST(MeshOps, RemoveLongEdgeFaces) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 3)};
  mesh.faces = {{0, 1, 2}, {0, 1, 3}};
  EXPECT_EQ(remove_long_edge_faces(mesh, 1.5), 1u);  // the second has edges of 3 and √10
  ASSERT_EQ(mesh.faces.size(), 1u);
  EXPECT_EQ(mesh.faces[0], (Face{0, 1, 2}));
  EXPECT_EQ(remove_long_edge_faces(mesh, std::sqrt(2.0)), 0u);  // the limit itself is kept
  EXPECT_THROW(remove_long_edge_faces(mesh, 0.0), InputError);
  EXPECT_THROW(remove_long_edge_faces(mesh, -1.0), InputError);
  EXPECT_THROW(remove_long_edge_faces(mesh, std::nan("")), InputError);
}

TEST(MeshOps, RemoveUnusedVerticesRenumbers) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(9, 9, 9), Vec3(0, 0, 0), Vec3(9, 9, 9), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  mesh.vertex_normals = {Vec3::UnitX(), Vec3::UnitZ(), Vec3::UnitX(), Vec3::UnitZ(), Vec3::UnitY()};
  mesh.faces = {{1, 3, 4}};
  const std::vector<std::uint32_t> old = remove_unused_vertices(mesh);
  EXPECT_EQ(old, (std::vector<std::uint32_t>{1, 3, 4}));
  EXPECT_EQ(mesh.faces[0], (Face{0, 1, 2}));
  EXPECT_EQ(mesh.vertices[1], Vec3(1, 0, 0));
  EXPECT_EQ(mesh.vertex_normals[2], Vec3::UnitY());
}

TEST(MeshOps, FaceNormalsFollowWinding) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  mesh.faces = {{0, 1, 2}, {0, 2, 1}, {0, 0, 1}};
  const std::vector<Vec3> n = face_normals(mesh);
  EXPECT_LT((n[0] - Vec3::UnitZ()).norm(), kNormalTol);
  EXPECT_LT((n[1] + Vec3::UnitZ()).norm(), kNormalTol);
  EXPECT_EQ(n[2], Vec3::Zero());
}

TEST(MeshOps, OrientFacesToView) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  mesh.faces = {{0, 1, 2}, {0, 2, 1}};
  // A sensor looking down (−z) sees the +z side: the second face is flipped.
  EXPECT_EQ(orient_faces_to_view(mesh, -Vec3::UnitZ()), 1u);
  for (const Vec3& n : face_normals(mesh)) EXPECT_GT(n.z(), 0.0);
  // A camera looking along +z from below: both flip.
  EXPECT_EQ(orient_faces_to_view(mesh, Vec3(0, 0, 2)), 2u);
  for (const Vec3& n : face_normals(mesh)) EXPECT_LT(n.z(), 0.0);
}

TEST(MeshOps, OrientFacesToPoint) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, -2), Vec3(1, 0, -2), Vec3(0, 1, -2), Vec3(5, 0, 0), Vec3(5, 1, 0), Vec3(5, 0, 1)};
  mesh.faces = {{0, 2, 1}, {3, 4, 5}};  // floor below the sensor, wall at x = 5
  EXPECT_EQ(orient_faces_to_point(mesh, Vec3::Zero()), 2u);
  const std::vector<Vec3> n = face_normals(mesh);
  EXPECT_LT((n[0] - Vec3::UnitZ()).norm(), kNormalTol);
  EXPECT_LT((n[1] + Vec3::UnitX()).norm(), kNormalTol);
}

TEST(MeshOps, VertexNormalsAreAreaWeighted) {
  // Vertex 0 is shared by a face of area 2 in the z = 0 plane (normal +z) and a face of
  // area 0.5 in the x = 0 plane (normal +x): mean direction (0.5, 0, 2) normalized.
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(7, 7, 7)};
  mesh.faces = {{0, 1, 2}, {0, 3, 4}};
  compute_vertex_normals(mesh);
  ASSERT_EQ(mesh.vertex_normals.size(), 6u);
  EXPECT_LT((mesh.vertex_normals[0] - Vec3(0.5, 0, 2).normalized()).norm(), kNormalTol);
  EXPECT_LT((mesh.vertex_normals[1] - Vec3::UnitZ()).norm(), kNormalTol);
  EXPECT_LT((mesh.vertex_normals[4] - Vec3::UnitX()).norm(), kNormalTol);
  EXPECT_EQ(mesh.vertex_normals[5], Vec3::Zero());  // no face
}

TEST(MeshOps, MedianEdgeLength) {
  TriangleMesh mesh;
  // Edges 3, 4, 5 (a 3-4-5 triangle) and 1, 1, √2: sorted 1, 1, √2, 3, 4, 5 -> element 3.
  mesh.vertices = {Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(3, 4, 0), Vec3(10, 0, 0), Vec3(11, 0, 0), Vec3(10, 1, 0)};
  mesh.faces = {{0, 1, 2}, {3, 4, 5}};
  EXPECT_DOUBLE_EQ(median_edge_length(mesh), 3.0);
  EXPECT_EQ(median_edge_length(TriangleMesh{}), 0.0);
}

}  // namespace
}  // namespace aimpath::surface
