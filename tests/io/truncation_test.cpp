// Fuzz-ish robustness: valid binary PLY, PCD and STL files cut at every byte offset must
// give an InputError (never a crash, a hang or a huge allocation), and seeded random byte
// corruption must give either a result or an InputError. Runs under ASan+UBSan as well.
#include <gtest/gtest.h>
#include <liblzf/lzf.h>

#include <random>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::put;
using test::write_file;

enum class As { kCloud, kMesh };

void read_as(const std::filesystem::path& path, As as) {
  if (as == As::kCloud) read_cloud(path);
  else read_mesh(path);
}

// Every prefix shorter than the file (or a seeded sample of them when the file is big).
void expect_every_prefix_fails(const std::string& bytes, const std::string& name, As as,
                               std::size_t max_offsets = SIZE_MAX) {
  test::ScratchDir dir;
  const auto path = dir / name;
  write_file(path, bytes);
  ASSERT_NO_THROW(read_as(path, as)) << "the untruncated file must be valid";
  std::vector<std::size_t> offsets;
  if (bytes.size() <= max_offsets) {
    for (std::size_t n = 0; n < bytes.size(); ++n) offsets.push_back(n);
  } else {
    std::mt19937 rng(1234);
    std::uniform_int_distribution<std::size_t> pick(0, bytes.size() - 1);
    for (std::size_t i = 0; i < max_offsets; ++i) offsets.push_back(pick(rng));
    offsets.push_back(bytes.size() - 1);
  }
  for (std::size_t n : offsets) {
    write_file(path, bytes.substr(0, n));
    EXPECT_THROW(read_as(path, as), InputError) << name << " cut to " << n << " of " << bytes.size() << " bytes";
  }
}

void expect_corruption_is_safe(const std::string& bytes, const std::string& name, As as, std::uint32_t seed) {
  test::ScratchDir dir;
  const auto path = dir / name;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> where(0, bytes.size() - 1);
  std::uniform_int_distribution<int> value(0, 255);
  for (int trial = 0; trial < 300; ++trial) {
    std::string b = bytes;
    for (int k = 0; k < 1 + trial % 4; ++k) b[where(rng)] = static_cast<char>(value(rng));
    write_file(path, b);
    try {
      read_as(path, as);
    } catch (const InputError&) {
      // expected for most corruptions
    } catch (const std::exception& e) {
      ADD_FAILURE() << name << " trial " << trial << ": not an InputError: " << e.what();
    }
  }
}

std::string binary_ply_mesh(bool big_endian) {
  std::string b = std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\ncomment cut me\nelement vertex 4\nproperty float x\nproperty double y\nproperty short z\n"
                  "property uchar flags\nelement face 2\nproperty list uchar int vertex_indices\n"
                  "property list ushort float uv\nend_header\n";
  for (int i = 0; i < 4; ++i) {
    put<float>(b, static_cast<float>(i & 1), big_endian);
    put<double>(b, static_cast<double>(i >> 1), big_endian);
    put<std::int16_t>(b, static_cast<std::int16_t>(i), big_endian);
    put<std::uint8_t>(b, 7);
  }
  for (int f = 0; f < 2; ++f) {
    put<std::uint8_t>(b, 3);
    for (int i : {0, 1 + f, 2 + f}) put<std::int32_t>(b, i, big_endian);
    put<std::uint16_t>(b, 2, big_endian);
    put<float>(b, 0.5f, big_endian);
    put<float>(b, 0.25f, big_endian);
  }
  return b;
}

TEST(Truncation, BinaryPlyMeshInBothByteOrders) {
  for (bool big : {false, true}) {
    expect_every_prefix_fails(binary_ply_mesh(big), "m.ply", As::kMesh);
    expect_every_prefix_fails(binary_ply_mesh(big), "m.ply", As::kCloud);
  }
}

TEST(Truncation, WrittenBinaryPlyCloud) {
  test::ScratchDir dir;
  PointCloud cloud;
  for (int i = 0; i < 10; ++i) cloud.points.emplace_back(i, -i, 0.5 * i);
  cloud.width = cloud.points.size();
  write_ply(dir / "c.ply", cloud);
  expect_every_prefix_fails(test::read_bytes(dir / "c.ply"), "c.ply", As::kCloud);
}

TEST(Truncation, RealMeshLabCube) {
  expect_every_prefix_fails(test::read_bytes(std::filesystem::path(AIMPATH_REAL_DATA) / "cube.ply"), "cube.ply",
                            As::kMesh);
}

std::string pcd_header(const std::string& data, int n) {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " +
         std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA " + data + "\n";
}

TEST(Truncation, BinaryPcd) {
  std::string b = pcd_header("binary", 8);
  for (int i = 0; i < 8; ++i) {
    for (int c = 0; c < 3; ++c) put<float>(b, static_cast<float>(i + c));
    put<std::uint32_t>(b, 0x00FF00u);
  }
  expect_every_prefix_fails(b, "b.pcd", As::kCloud);
}

TEST(Truncation, BinaryCompressedPcd) {
  std::string raw;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 50; ++i) put<float>(raw, static_cast<float>(i * (c + 1)));
  for (int i = 0; i < 50; ++i) put<std::uint32_t>(raw, 0x00FF00u);
  std::string packed(raw.size() * 2, '\0');
  const unsigned n = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                                  static_cast<unsigned>(packed.size()));
  ASSERT_GT(n, 0u);
  packed.resize(n);
  std::string b = pcd_header("binary_compressed", 50);
  put<std::uint32_t>(b, n);
  put<std::uint32_t>(b, static_cast<std::uint32_t>(raw.size()));
  b += packed;
  expect_every_prefix_fails(b, "c.pcd", As::kCloud);
  expect_corruption_is_safe(b, "c.pcd", As::kCloud, 99);
}

TEST(Truncation, RealCompressedPcdSampledOffsets) {
  // PCL leaves padding after the compressed block; cutting into it leaves a valid file,
  // so cut only up to the block's end (header, two sizes, compressed bytes).
  std::string bytes = test::read_bytes(std::filesystem::path(AIMPATH_REAL_DATA) / "milk.pcd");
  const std::string data_line = "DATA binary_compressed\n";
  const std::size_t body = bytes.find(data_line) + data_line.size();
  std::uint32_t compressed = 0;
  std::memcpy(&compressed, bytes.data() + body, 4);  // little-endian, as on the test machines
  ASSERT_LE(body + 8 + compressed, bytes.size());
  bytes.resize(body + 8 + compressed);
  // A seeded sample: each read of milk.pcd decompresses the whole cloud.
  expect_every_prefix_fails(bytes, "milk.pcd", As::kCloud, 40);
}

TEST(Truncation, BinaryStl) {
  for (const char* header : {"binary", "solid but binary"}) {
    std::string b = header;
    b.resize(80, ' ');
    put<std::uint32_t>(b, 3);
    for (int t = 0; t < 3; ++t) {
      for (int c = 0; c < 3; ++c) put<float>(b, 0.f);
      for (const Vec3& v : {Vec3(0, 0, t), Vec3(1, 0, t), Vec3(0, 1, t)})
        for (int c = 0; c < 3; ++c) put<float>(b, static_cast<float>(v[c]));
      put<std::uint16_t>(b, 0);
    }
    expect_every_prefix_fails(b, "t.stl", As::kMesh);
  }
}

TEST(Corruption, RandomBytesGiveAResultOrAnInputError) {
  expect_corruption_is_safe(binary_ply_mesh(false), "m.ply", As::kMesh, 1);
  expect_corruption_is_safe(binary_ply_mesh(true), "m.ply", As::kCloud, 2);
  expect_corruption_is_safe(test::read_bytes(std::filesystem::path(AIMPATH_REAL_DATA) / "cube.ply"), "cube.ply",
                            As::kMesh, 3);
  std::string ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  expect_corruption_is_safe(ascii, "a.ply", As::kMesh, 4);
  expect_corruption_is_safe("# c\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                            "POINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
                            "a.pcd", As::kCloud, 5);
  expect_corruption_is_safe("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\nf -1 -2 -3 -4\n", "a.obj", As::kMesh, 6);
  expect_corruption_is_safe("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                            "endloop\nendfacet\nendsolid s\n",
                            "a.stl", As::kMesh, 7);
  expect_corruption_is_safe("x,y,z\n1,2,3\n4,5,6\n", "a.csv", As::kCloud, 8);
}

}  // namespace
}  // namespace aimpath::io
