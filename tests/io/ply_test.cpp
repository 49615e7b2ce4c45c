// PLY reader and writer: hand-written files in every encoding and scalar type, round
// trips through the writer, and every malformed-input case.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::expect_error;
using test::put;
using test::write_file;

TEST(PlyReader, AsciiWithCrlfCommentsObjInfoAndExtraProperties) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "a.ply",
                               "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info scanner 7\r\n"
                               "element vertex 3\r\nproperty float intensity\r\nproperty float x\r\n"
                               "property float y\r\nproperty float z\r\nproperty uchar red\r\n"
                               "element camera 1\r\nproperty float fov\r\nend_header\r\n"
                               "9 1 2 3 255\r\n9 -4.5 5e-1 6 0\r\n9 7 8 +9 1\r\n60\r\n");
  const CloudLoad load = read_cloud(path);
  ASSERT_EQ(load.cloud.size(), 3u);
  EXPECT_EQ(load.points_read, 3u);
  EXPECT_FALSE(load.cloud.organized());
  EXPECT_EQ(load.cloud.points[0], Vec3(1, 2, 3));
  EXPECT_EQ(load.cloud.points[1], Vec3(-4.5, 0.5, 6));
  EXPECT_EQ(load.cloud.points[2], Vec3(7, 8, 9));
  EXPECT_TRUE(load.warnings.empty());
}

// Every type name and alias, in all three encodings, for coordinates and for an ignored
// property; values are small integers that every type holds exactly.
class PlyScalarTypes : public ::testing::TestWithParam<const char*> {};

std::string encode(const std::string& type, double v, bool big) {
  std::string b;
  if (type == "char" || type == "int8") put<std::int8_t>(b, static_cast<std::int8_t>(v), big);
  else if (type == "uchar" || type == "uint8") put<std::uint8_t>(b, static_cast<std::uint8_t>(v), big);
  else if (type == "short" || type == "int16") put<std::int16_t>(b, static_cast<std::int16_t>(v), big);
  else if (type == "ushort" || type == "uint16") put<std::uint16_t>(b, static_cast<std::uint16_t>(v), big);
  else if (type == "int" || type == "int32") put<std::int32_t>(b, static_cast<std::int32_t>(v), big);
  else if (type == "uint" || type == "uint32") put<std::uint32_t>(b, static_cast<std::uint32_t>(v), big);
  else if (type == "float" || type == "float32") put<float>(b, static_cast<float>(v), big);
  else put<double>(b, v, big);
  return b;
}

TEST_P(PlyScalarTypes, ReadInEveryEncoding) {
  const std::string type = GetParam();
  const std::vector<Vec3> expected{{1, 2, 3}, {4, 5, 6}, {0, 7, 100}};
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    SCOPED_TRACE(std::string(type) + " " + format);
    test::ScratchDir dir;
    const bool big = std::string(format) == "binary_big_endian";
    std::string text = std::string("ply\nformat ") + format + " 1.0\nelement vertex 3\nproperty " + type +
                       " x\nproperty " + type + " extra\nproperty " + type + " y\nproperty " + type +
                       " z\nend_header\n";
    for (const Vec3& p : expected) {
      if (std::string(format) == "ascii") {
        text += std::to_string(static_cast<int>(p.x())) + " 9 " + std::to_string(static_cast<int>(p.y())) + " " +
                std::to_string(static_cast<int>(p.z())) + "\n";
      } else {
        text += encode(type, p.x(), big) + encode(type, 9, big) + encode(type, p.y(), big) + encode(type, p.z(), big);
      }
    }
    const CloudLoad load = read_cloud(write_file(dir / "t.ply", text));
    ASSERT_EQ(load.cloud.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(load.cloud.points[i], expected[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(AllNames, PlyScalarTypes,
                         ::testing::Values("char", "int8", "uchar", "uint8", "short", "int16", "ushort", "uint16",
                                           "int", "int32", "uint", "uint32", "float", "float32", "double",
                                           "float64"));

TEST(PlyReader, BigEndianFloatMeshWithQuadAndAnyListTypes) {
  // A unit square as one quad (list ushort short vertex_index) plus a triangle lifted off it.
  for (const auto& [count_type, index_type] :
       std::vector<std::pair<std::string, std::string>>{{"uchar", "int"}, {"ushort", "short"}, {"uint", "uint"},
                                                        {"char", "uchar"}, {"int", "int32"}}) {
    SCOPED_TRACE(count_type + " " + index_type);
    test::ScratchDir dir;
    std::string text = "ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
                       "property float z\nelement face 2\nproperty list " + count_type + " " + index_type +
                       " vertex_index\nproperty list uchar float texcoord\nend_header\n";
    for (const Vec3& p : {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)})
      for (int c = 0; c < 3; ++c) put<float>(text, static_cast<float>(p[c]), true);
    text += encode(count_type, 4, true);
    for (int i : {0, 1, 2, 3}) text += encode(index_type, i, true);
    put<std::uint8_t>(text, 2);
    put<float>(text, 0.5f, true);
    put<float>(text, 0.25f, true);
    text += encode(count_type, 3, true);
    for (int i : {0, 1, 4}) text += encode(index_type, i, true);
    put<std::uint8_t>(text, 0);
    const auto path = write_file(dir / "m.ply", text);
    EXPECT_TRUE(is_mesh_file(path));
    const MeshLoad load = read_mesh(path);
    EXPECT_EQ(load.faces_read, 2u);
    ASSERT_EQ(load.mesh.num_faces(), 3u);
    // Fan from the first corner: (0,1,2), (0,2,3), then the triangle.
    EXPECT_EQ(load.mesh.faces[0], (Face{0, 1, 2}));
    EXPECT_EQ(load.mesh.faces[1], (Face{0, 2, 3}));
    EXPECT_EQ(load.mesh.faces[2], (Face{0, 1, 4}));
    EXPECT_EQ(load.mesh.vertices[2], Vec3(1, 1, 0));
  }
}

TEST(PlyReader, DropsDegenerateAndDuplicateFacesAndCountsThem) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "d.ply",
                               "ply\nformat ascii 1.0\nelement vertex 5\nproperty double x\nproperty double y\n"
                               "property double z\nelement face 6\nproperty list uchar int vertex_indices\n"
                               "end_header\n0 0 0\n1 0 0\n0 1 0\n2 0 0\n1 1 1\n"
                               "3 0 1 2\n"     // kept
                               "3 2 0 1\n"     // same vertex set, rotated: duplicate
                               "3 0 2 1\n"     // same set, flipped: duplicate
                               "3 0 0 1\n"     // repeated index
                               "3 0 1 3\n"     // collinear: zero area
                               "3 1 2 4\n");   // kept
  const MeshLoad load = read_mesh(path);
  EXPECT_EQ(load.faces_read, 6u);
  EXPECT_EQ(load.dropped_duplicate, 2u);
  EXPECT_EQ(load.dropped_degenerate, 2u);
  ASSERT_EQ(load.mesh.num_faces(), 2u);
  EXPECT_EQ(load.mesh.faces[1], (Face{1, 2, 4}));
  EXPECT_EQ(load.warnings.size(), 2u);
}

TEST(PlyReader, NonFinitePointsOfAnUnorganizedCloudAreDroppedAndReported) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "n.ply",
                               "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n1 2 3\nnan 0 0\n0 inf 0\n4 5 6\n");
  const CloudLoad load = read_cloud(path);
  EXPECT_EQ(load.points_read, 4u);
  EXPECT_EQ(load.dropped_nonfinite, 2u);
  ASSERT_EQ(load.cloud.size(), 2u);
  EXPECT_EQ(load.cloud.width, 2u);
  EXPECT_EQ(load.cloud.points[1], Vec3(4, 5, 6));
  ASSERT_EQ(load.warnings.size(), 1u);
  EXPECT_NE(load.warnings[0].find("dropped 2 of 4"), std::string::npos);
}

TEST(PlyReader, MeshReadAsCloudGivesItsVertices) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "m.ply",
                               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                               "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                               "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const CloudLoad load = read_cloud(path);
  ASSERT_EQ(load.cloud.size(), 3u);
  EXPECT_EQ(load.cloud.points[1], Vec3(1, 0, 0));
}

// ---- writer round trips ----

std::vector<Vec3> random_points(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::vector<Vec3> p(n);
  for (auto& q : p) q = Vec3(u(rng), u(rng), u(rng));
  p[0] = Vec3(1e-300, -0.0, 6.02e23);  // extremes the text form must keep exactly
  p[1] = Vec3(0.1, 1.0 / 3.0, -std::numeric_limits<double>::max());
  return p;
}

TEST(PlyWriter, CloudRoundTripIsBitExactInBothEncodings) {
  for (PlyEncoding enc : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
    test::ScratchDir dir;
    PointCloud cloud;
    cloud.points = random_points(200, 7);
    cloud.width = cloud.points.size();
    write_ply(dir / "c.ply", cloud, enc);
    const CloudLoad back = read_cloud(dir / "c.ply");
    ASSERT_EQ(back.cloud.size(), cloud.size());
    EXPECT_FALSE(back.cloud.organized());
    // Binary stores the doubles; ascii prints the shortest text that parses back to the
    // same double, so both are exact, not merely close.
    for (std::size_t i = 0; i < cloud.size(); ++i)
      for (int c = 0; c < 3; ++c)
        EXPECT_EQ(std::bit_cast<std::uint64_t>(back.cloud.points[i][c]),
                  std::bit_cast<std::uint64_t>(cloud.points[i][c]));
  }
}

TEST(PlyWriter, OrganizedCloudKeepsGridAndNaNs) {
  for (PlyEncoding enc : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
    test::ScratchDir dir;
    PointCloud cloud;
    cloud.width = 4;
    cloud.height = 3;
    cloud.points = random_points(12, 3);
    cloud.points[5] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    write_ply(dir / "g.ply", cloud, enc);
    const CloudLoad back = read_cloud(dir / "g.ply");
    EXPECT_EQ(back.cloud.width, 4u);
    EXPECT_EQ(back.cloud.height, 3u);
    ASSERT_EQ(back.cloud.size(), 12u);
    EXPECT_EQ(back.invalid_kept, 1u);
    EXPECT_TRUE(back.cloud.points[5].array().isNaN().all());
    EXPECT_EQ(back.cloud.points[6], cloud.points[6]);
  }
}

TEST(PlyWriter, MeshWithNormalsRoundTripsInBothEncodings) {
  TriangleMesh mesh;
  mesh.vertices = random_points(30, 11);
  mesh.vertices[0] = Vec3(0.5, -0.25, 3.0);  // the cloud test's extremes would overflow the area test
  mesh.vertices[1] = Vec3(1e-3, 7.0, -2.0);
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::uint32_t> pick(0, 29);
  while (mesh.faces.size() < 40) {
    const Face f{pick(rng), pick(rng), pick(rng)};
    if (f[0] != f[1] && f[1] != f[2] && f[0] != f[2]) mesh.faces.push_back(f);
  }
  for (const Vec3& p : mesh.vertices) mesh.vertex_normals.push_back(p.normalized());
  for (PlyEncoding enc : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
    test::ScratchDir dir;
    write_ply(dir / "m.ply", mesh, enc);
    ASSERT_TRUE(is_mesh_file(dir / "m.ply"));
    const MeshLoad back = read_mesh(dir / "m.ply");
    // Random faces may repeat a vertex set; those come back dropped as duplicates.
    ASSERT_EQ(back.mesh.num_faces() + back.dropped_duplicate, mesh.num_faces());
    EXPECT_EQ(back.mesh.vertices, mesh.vertices);
    ASSERT_EQ(back.mesh.vertex_normals.size(), mesh.vertices.size());
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
      EXPECT_LT((back.mesh.vertex_normals[i] - mesh.vertex_normals[i]).norm(), 1e-15);  // renormalized
    if (back.dropped_duplicate == 0) {
      EXPECT_EQ(back.mesh.faces, mesh.faces);
    }
  }
}

TEST(PlyWriter, RejectsFaceIndexOutOfRangeAndMismatchedNormals) {
  test::ScratchDir dir;
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  mesh.faces = {{0, 1, 3}};
  expect_error<InputError>([&] { write_ply(dir / "bad.ply", mesh); }, {"bad.ply", "face 0", "out of range"});
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.ply"));
  mesh.faces = {{0, 1, 2}};
  mesh.vertex_normals = {Vec3::UnitZ()};
  expect_error<InputError>([&] { write_ply(dir / "bad.ply", mesh); }, {"1 vertex normals for 3 vertices"});
}

TEST(PlyWriter, UnwritableFolderIsAnIoError) {
  test::ScratchDir dir;
  PointCloud cloud;
  cloud.points = {Vec3(1, 2, 3)};
  cloud.width = 1;
  expect_error<IoError>([&] { write_ply(dir / "no_such_folder" / "c.ply", cloud); }, {"c.ply"});
}

// ---- malformed input ----

const std::string kVertexHeader =
    "element vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";

void expect_bad_ply(const std::string& text, std::initializer_list<std::string> pieces) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "bad.ply", text);
  expect_error<InputError>([&] { read_cloud(path); }, pieces);
}

TEST(PlyMalformed, NotPly) { expect_bad_ply("plyx\nformat ascii 1.0\n", {"bad.ply", "line 1", "'ply'"}); }
TEST(PlyMalformed, UnknownFormat) {
  expect_bad_ply("ply\nformat binary_little_endain 1.0\n" + kVertexHeader, {"line 2", "unknown format", "binary_little_endain"});
}
TEST(PlyMalformed, MisspelledPropertyType) {
  expect_bad_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\nend_header\n1\n",
                 {"line 4", "unknown property type 'flaot'", "float32"});
}
TEST(PlyMalformed, MissingZ) {
  expect_bad_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
                 {"line 3", "no property 'z'"});
}
TEST(PlyMalformed, NoEndHeader) {
  expect_bad_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", {"without 'end_header'"});
}
TEST(PlyMalformed, NoFormat) {
  expect_bad_ply("ply\n" + kVertexHeader + "1 2 3\n4 5 6\n", {"no 'format'"});
}
TEST(PlyMalformed, UnknownKeyword) {
  expect_bad_ply("ply\nformat ascii 1.0\nelemnt vertex 1\n", {"line 3", "unknown header keyword 'elemnt'"});
}
TEST(PlyMalformed, PropertyBeforeElement) {
  expect_bad_ply("ply\nformat ascii 1.0\nproperty float x\n", {"line 3", "before any 'element'"});
}
TEST(PlyMalformed, NegativeElementCount) {
  expect_bad_ply("ply\nformat ascii 1.0\nelement vertex -3\n", {"line 3", "non-negative"});
}
TEST(PlyMalformed, VertexElementTwice) {
  expect_bad_ply("ply\nformat ascii 1.0\n" + kVertexHeader.substr(0, kVertexHeader.size() - 11) + kVertexHeader,
                 {"line 7", "element 'vertex' declared twice"});
}
TEST(PlyMalformed, NoVertexElement) {
  expect_bad_ply("ply\nformat ascii 1.0\nelement thing 1\nproperty float a\nend_header\n1\n", {"no 'vertex' element"});
}
TEST(PlyMalformed, NonNumericAsciiValue) {
  expect_bad_ply("ply\nformat ascii 1.0\n" + kVertexHeader + "1 2 3\n4 five 6\n",
                 {"line 9", "vertex 1 of 2", "property y", "'five' is not a number"});
}
TEST(PlyMalformed, AsciiFileEndsEarly) {
  // Long enough to pass the size check (2 bytes per value), short of one value.
  expect_bad_ply("ply\nformat ascii 1.0\n" + kVertexHeader + "1.0 2.0 3.0\n4.0 5.0\n",
                 {"line 9", "vertex 1 of 2: property z: file ends"});
}
TEST(PlyMalformed, AsciiCountLargerThanTheFileCouldHold) {
  const std::string text = "ply\nformat ascii 1.0\n" + kVertexHeader;
  expect_bad_ply(text + "1 2 3\n4 5\n", {"byte " + std::to_string(text.size()), "declares 2 elements of at least 6 bytes",
                                         "only 10 bytes"});
}
TEST(PlyMalformed, DeclaredCountLargerThanTheFileCouldHold) {
  std::string text = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\nproperty float x\n"
                     "property float y\nproperty float z\nend_header\n";
  const std::size_t body = text.size();
  put<float>(text, 1.f);
  expect_bad_ply(text, {"byte " + std::to_string(body), "declares 4000000000000 elements of at least 12 bytes", "only 4 bytes"});
}
TEST(PlyMalformed, BinaryTruncatedInsideAVertexIsCaughtBeforeReading) {
  std::string text = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\n"
                     "property float y\nproperty float z\nelement face 0\nend_header\n";
  const std::size_t body = text.size();
  put<double>(text, 1.0);
  put<float>(text, 2.f);
  put<std::uint16_t>(text, 0);  // 2 of z's 4 bytes
  expect_bad_ply(text, {"byte " + std::to_string(body), "1 elements of at least 16 bytes", "only 14 bytes"});
}

void expect_bad_mesh(const std::string& text, std::initializer_list<std::string> pieces) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "bad.ply", text);
  expect_error<InputError>([&] { read_mesh(path); }, pieces);
}

const std::string kTriangleVerts = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";

TEST(PlyMalformed, FaceIndexOutOfRangeNamesTheFace) {
  expect_bad_mesh("ply\nformat ascii 1.0\n" + kTriangleVerts +
                      "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                      "3 0 1 2\n3 0 1 3\n",
                  {"bad.ply", "line 14", "face 1 of 2: vertex index 3 out of range (3 vertices)"});
}
TEST(PlyMalformed, NegativeFaceIndex) {
  std::string text = "ply\nformat binary_little_endian 1.0\n" + kTriangleVerts +
                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 9; ++i) put<float>(text, static_cast<float>(i));
  put<std::uint8_t>(text, 3);
  for (int i : {0, -1, 2}) put<std::int32_t>(text, i);
  expect_bad_mesh(text, {"face 0 of 1: vertex index -1 out of range"});
}
TEST(PlyMalformed, ListCountRunsPastTheEnd) {
  std::string text = "ply\nformat binary_little_endian 1.0\n" + kTriangleVerts +
                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 9; ++i) put<float>(text, static_cast<float>(i));
  put<std::uint8_t>(text, 200);
  for (int i : {0, 1, 2}) put<std::int32_t>(text, i);
  expect_bad_mesh(text, {"element face 0 of 1: property vertex_indices: file ends"});
}
TEST(PlyMalformed, NegativeListCount) {
  expect_bad_mesh("ply\nformat ascii 1.0\n" + kTriangleVerts +
                      "element face 1\nproperty list char int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n-2 0 1\n",
                  {"line 13", "negative list count -2"});
}
TEST(PlyMalformed, FloatListCountType) {
  expect_bad_mesh("ply\nformat ascii 1.0\n" + kTriangleVerts +
                      "element face 1\nproperty list float int vertex_indices\nend_header\n",
                  {"line 8", "count type 'float' is not an integer type"});
}
TEST(PlyMalformed, FaceWithoutIndexList) {
  expect_bad_mesh("ply\nformat ascii 1.0\n" + kTriangleVerts +
                      "element face 1\nproperty list uchar int corners\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                  {"line 7", "no list property 'vertex_indices' or 'vertex_index'"});
}
TEST(PlyMalformed, CloudFileReadAsMeshHasNoFaces) {
  expect_bad_mesh("ply\nformat ascii 1.0\n" + kTriangleVerts + "end_header\n0 0 0\n1 0 0\n0 1 0\n", {"no faces"});
}
TEST(PlyMalformed, AllPointsNonFinite) {
  expect_bad_ply("ply\nformat ascii 1.0\n" + kVertexHeader + "nan 1 2\n3 -inf 4\n", {"bad.ply", "no finite points"});
}
TEST(PlyMalformed, NoPointsAtAll) {
  expect_bad_ply("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
                 "end_header\n",
                 {"no finite points"});
}

}  // namespace
}  // namespace aimpath::io
