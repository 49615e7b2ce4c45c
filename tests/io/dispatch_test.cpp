// Choosing a reader by extension, telling meshes from clouds, and file-level errors.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/format.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::expect_error;
using test::write_file;

TEST(Dispatch, FormatFromExtensionIgnoresCase) {
  EXPECT_EQ(format_from_path("a/b/scan.PLY"), FileFormat::kPly);
  EXPECT_EQ(format_from_path("scan.Pcd"), FileFormat::kPcd);
  EXPECT_EQ(format_from_path("scan.xyz"), FileFormat::kXyz);
  EXPECT_EQ(format_from_path("scan.csv"), FileFormat::kXyz);
  EXPECT_EQ(format_from_path("scan.TXT"), FileFormat::kXyz);
  EXPECT_EQ(format_from_path("part.obj"), FileFormat::kObj);
  EXPECT_EQ(format_from_path("part.StL"), FileFormat::kStl);
}

TEST(Dispatch, UnknownOrMissingExtensionListsTheKnownOnes) {
  expect_error<InputError>([] { format_from_path("scan.plyy"); },
                           {"scan.plyy", "unknown extension '.plyy'", ".ply .pcd .xyz .csv .txt .obj .stl"});
  expect_error<InputError>([] { read_cloud("dir/scan"); }, {"dir/scan", "no file extension", ".stl"});
  expect_error<InputError>([] { read_mesh("part.3ds"); }, {"part.3ds", "'.3ds'"});
}

TEST(Dispatch, MissingFolderOrUnreadableFileIsAnIoError) {
  test::ScratchDir dir;
  expect_error<IoError>([&] { read_cloud(dir / "absent.pcd"); }, {"absent.pcd", "no such file"});
  expect_error<IoError>([&] { read_mesh(dir / "absent.stl"); }, {"absent.stl", "no such file"});
  expect_error<IoError>([&] { is_mesh_file(dir / "absent.ply"); }, {"absent.ply"});
  std::filesystem::create_directories(dir / "folder.ply");
  expect_error<IoError>([&] { read_cloud(dir / "folder.ply"); }, {"folder.ply", "is a folder"});
  const auto locked = write_file(dir / "locked.xyz", "1 2 3\n");
  ::chmod(locked.c_str(), 0);
  if (::geteuid() != 0) {  // root reads anything
    expect_error<IoError>([&] { read_cloud(locked); }, {"locked.xyz", "permission denied"});
  }
}

TEST(Dispatch, EmptyFileIsAnInputError) {
  test::ScratchDir dir;
  for (const char* name : {"e.ply", "e.pcd", "e.xyz", "e.obj", "e.stl"}) {
    const auto path = write_file(dir / name, "");
    expect_error<InputError>([&] { read_cloud(path); }, {name, "empty file"});
  }
}

TEST(Dispatch, IsMeshFileByFormatAndContent) {
  test::ScratchDir dir;
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  EXPECT_TRUE(is_mesh_file(write_file(dir / "m.ply", head + "element face 1\nproperty list uchar int vertex_index\n"
                                                            "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")));
  EXPECT_FALSE(is_mesh_file(write_file(dir / "c.ply", head + "end_header\n0 0 0\n1 0 0\n0 1 0\n")));
  EXPECT_FALSE(is_mesh_file(write_file(dir / "z.ply", head + "element face 0\nproperty list uchar int vertex_index\n"
                                                            "end_header\n0 0 0\n1 0 0\n0 1 0\n")));
  EXPECT_FALSE(is_mesh_file(write_file(dir / "c.pcd", "anything")));
  EXPECT_FALSE(is_mesh_file(write_file(dir / "c.csv", "1,2,3\n")));
  EXPECT_TRUE(is_mesh_file(write_file(dir / "m.obj", "v 0 0 0\n  f 1 1 1\n")));
  EXPECT_FALSE(is_mesh_file(write_file(dir / "c.obj", "v 0 0 0\nfo 1\n")));
  expect_error<InputError>([&] { is_mesh_file(write_file(dir / "bad.ply", "ply\nformat ascii 1.0\nelement face 1\n")); },
                           {"bad.ply", "without 'end_header'"});
}

TEST(Dispatch, CloudFormatsAreNotMeshes) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "c.xyz", "1 2 3\n");
  expect_error<InputError>([&] { read_mesh(path); }, {"c.xyz", "not a mesh"});
}

}  // namespace
}  // namespace aimpath::io
