// STL reader: ascii and binary (detected by size, even when the header says "solid"),
// merging of equal corners, and bad input.
#include <gtest/gtest.h>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::expect_error;
using test::put;
using test::write_file;

// A tetrahedron (0,0,0) (1,0,0) (0,1,0) (0,0,1): 4 facets, 4 distinct corners.
const std::vector<std::array<Vec3, 3>> kTetra{
    {Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 0, 0)},
    {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)},
    {Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0)},
    {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)},
};

std::string binary_stl(const std::string& header80) {
  std::string b = header80;
  b.resize(80, ' ');
  put<std::uint32_t>(b, static_cast<std::uint32_t>(kTetra.size()));
  for (const auto& tri : kTetra) {
    for (int c = 0; c < 3; ++c) put<float>(b, 0.f);  // normal: ignored
    for (const Vec3& v : tri)
      for (int c = 0; c < 3; ++c) put<float>(b, c == 0 && v[c] == 0 ? -0.f : static_cast<float>(v[c]));
    put<std::uint16_t>(b, 0);
  }
  return b;
}

void expect_tetra(const MeshLoad& load) {
  EXPECT_EQ(load.faces_read, 4u);
  ASSERT_EQ(load.mesh.num_vertices(), 4u);  // -0 and +0 merged too
  ASSERT_EQ(load.mesh.num_faces(), 4u);
  for (std::size_t k = 0; k < 4; ++k)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(load.mesh.vertices[load.mesh.faces[k][c]], kTetra[k][c]);
}

TEST(StlReader, BinaryDetectedBySizeEvenWithSolidInTheHeader) {
  test::ScratchDir dir;
  for (const char* header : {"binary tetra", "solid tetra exported by a CAD tool"}) {
    const auto path = write_file(dir / "t.stl", binary_stl(header));
    EXPECT_TRUE(is_mesh_file(path));
    expect_tetra(read_mesh(path));
  }
}

TEST(StlReader, Ascii) {
  test::ScratchDir dir;
  std::string text = "solid tetra with a long name\n";
  for (const auto& tri : kTetra) {
    text += "  facet normal 0 0 0\n    outer loop\n";
    for (const Vec3& v : tri)
      text += "      vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\r\n";
    text += "    endloop\n  endfacet\n";
  }
  text += "endsolid tetra\n";
  const auto path = write_file(dir / "t.STL", text);
  expect_tetra(read_mesh(path));
  EXPECT_EQ(read_cloud(path).cloud.size(), 4u);
}

void expect_bad_stl(const std::string& text, std::initializer_list<std::string> pieces) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "bad.stl", text);
  expect_error<InputError>([&] { read_mesh(path); }, pieces);
}

TEST(StlMalformed, BinaryWithWrongSize) {
  std::string b = binary_stl("binary tetra");
  b.pop_back();
  expect_bad_stl(b, {"bad.stl", "byte 80", "declares 4 triangles, which need 84 + 50 x 4 = 284 bytes, but the file has 283"});
}
TEST(StlMalformed, TooShort) { expect_bad_stl("abc", {"not an STL", "3 bytes"}); }
TEST(StlMalformed, AsciiMissingEndloop) {
  expect_bad_stl("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendfacet\n",
                 {"line 7", "expected 'vertex' or 'endloop', found 'endfacet'"});
}
TEST(StlMalformed, AsciiNonNumericVertex) {
  expect_bad_stl("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 x 0\n", {"line 5", "vertex y = 'x'"});
}
TEST(StlMalformed, AsciiEndsInsideAFacet) {
  expect_bad_stl("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", {"line 4", "file ends inside facet 0"});
}
TEST(StlMalformed, AsciiLoopWithTwoVertices) {
  expect_bad_stl("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n",
                 {"line 6", "facet 0 has 2 vertices, needs 3"});
}
TEST(StlMalformed, AsciiWithoutFacets) { expect_bad_stl("solid empty\nendsolid empty\n", {"bad.stl", "no faces"}); }

}  // namespace
}  // namespace aimpath::io
