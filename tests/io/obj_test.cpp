// OBJ reader: every corner form, negative indices, quads, ignored statements, bad input.
#include <gtest/gtest.h>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::expect_error;
using test::write_file;

// A unit cube: 8 vertices, 6 quads (outward counter-clockwise) in four corner styles.
const std::string kCube =
    "# cube\nmtllib cube.mtl\no cube\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1 0.5 0.5 0.5\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\ng sides\nusemtl grey\ns off\n"
    "f 1 4 3 2\n"                  // bottom, plain
    "f 5/1 6/2 7/3 8/1\n"          // top, v/vt
    "f 1//1 2//1 6//1 5//1\n"      // front, v//vn
    "f -7/1/1 -6/2/1 -2/3/1 -3/1/1\n"  // right (2 3 7 6), negative, v/vt/vn
    "f -4 -8 -4 -4\n"              // degenerate: one vertex three times
    "l 1 2\np 3\n"
    "f 3 4 8 7\nf 4 1 5 8\n";

TEST(ObjReader, CornerFormsNegativeIndicesAndQuads) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "cube.obj", kCube);
  EXPECT_TRUE(is_mesh_file(path));
  const MeshLoad load = read_mesh(path);
  EXPECT_EQ(load.mesh.num_vertices(), 8u);
  EXPECT_EQ(load.faces_read, 7u);
  EXPECT_EQ(load.mesh.num_faces(), 12u);     // 6 quads, two triangles each
  EXPECT_EQ(load.dropped_degenerate, 2u);    // the fan of the degenerate quad
  EXPECT_EQ(load.mesh.faces[0], (Face{0, 3, 2}));
  EXPECT_EQ(load.mesh.faces[6], (Face{1, 2, 6}));  // first fan triangle of "right"
  // Outward winding: every face normal points away from the cube's centre.
  const Vec3 centre(0.5, 0.5, 0.5);
  for (const Face& f : load.mesh.faces) {
    const Vec3& a = load.mesh.vertices[f[0]];
    const Vec3 n = (load.mesh.vertices[f[1]] - a).cross(load.mesh.vertices[f[2]] - a);
    EXPECT_GT(n.dot(a - centre), 0.0);
  }
  // Read as a cloud: the 8 positions.
  EXPECT_EQ(read_cloud(path).cloud.size(), 8u);
}

TEST(ObjReader, ForwardReferenceIsAllowed) {
  test::ScratchDir dir;
  const MeshLoad load = read_mesh(write_file(dir / "f.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"));
  EXPECT_EQ(load.mesh.num_faces(), 1u);
}

TEST(ObjReader, NoFacesIsNotAMesh) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "p.obj", "v 0 0 0\nv 1 0 0\n");
  EXPECT_FALSE(is_mesh_file(path));
  expect_error<InputError>([&] { read_mesh(path); }, {"p.obj", "no faces"});
}

void expect_bad_obj(const std::string& text, std::initializer_list<std::string> pieces) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "bad.obj", text);
  expect_error<InputError>([&] { read_mesh(path); }, pieces);
}

const std::string kTri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

TEST(ObjMalformed, IndexOutOfRange) {
  expect_bad_obj(kTri + "f 1 2 3\nf 1 2 4\n", {"bad.obj", "line 5", "face 1: vertex index 4 out of range (3 vertices)"});
}
TEST(ObjMalformed, NegativeIndexBeforeTheFirstVertex) {
  expect_bad_obj(kTri + "f -1 -2 -4\n", {"line 4", "face 0", "relative vertex index -4"});
}
TEST(ObjMalformed, IndexZero) { expect_bad_obj(kTri + "f 0 1 2\n", {"line 4", "corner '0'"}); }
TEST(ObjMalformed, NonNumericCorner) { expect_bad_obj(kTri + "f 1 b/2 3\n", {"line 4", "corner 'b/2'"}); }
TEST(ObjMalformed, VertexWithTwoValues) { expect_bad_obj("v 1 2\n", {"line 1", "vertex needs x y z, found 2"}); }
TEST(ObjMalformed, NonNumericVertex) { expect_bad_obj("v 1 2 q\n", {"line 1", "vertex z = 'q' is not a number"}); }
TEST(ObjMalformed, NonFiniteVertexInAMesh) {
  expect_bad_obj("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", {"vertex 2: non-finite coordinate"});
}

}  // namespace
}  // namespace aimpath::io
