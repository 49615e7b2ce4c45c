// XYZ / CSV / TXT reader: separators, header line, comments, extra columns, bad input.
#include <gtest/gtest.h>

#include "aimpath/io/cloud_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::expect_error;
using test::write_file;

TEST(XyzReader, SpaceTabAndCommaSeparatedWithCommentsAndExtraColumns) {
  test::ScratchDir dir;
  const CloudLoad spaces = read_cloud(write_file(dir / "a.xyz", "# survey 12\n1 2 3\n\n  4\t5   6 0.9 # tail\n"));
  ASSERT_EQ(spaces.cloud.size(), 2u);
  EXPECT_EQ(spaces.cloud.points[1], Vec3(4, 5, 6));
  const CloudLoad commas = read_cloud(write_file(dir / "b.CSV", "1.5,2.5,3.5,200\r\n-1, -2 ,-3e2,0\r\n"));
  ASSERT_EQ(commas.cloud.size(), 2u);
  EXPECT_EQ(commas.cloud.points[0], Vec3(1.5, 2.5, 3.5));
  EXPECT_EQ(commas.cloud.points[1], Vec3(-1, -2, -300));
}

TEST(XyzReader, HeaderLineChoosesColumnsByName) {
  test::ScratchDir dir;
  const CloudLoad load = read_cloud(write_file(dir / "h.txt", "# exported\nintensity,Z,X,Y\n7,3,1,2\n8,6,4,5\n"));
  ASSERT_EQ(load.cloud.size(), 2u);
  EXPECT_EQ(load.cloud.points[0], Vec3(1, 2, 3));
  EXPECT_EQ(load.cloud.points[1], Vec3(4, 5, 6));
}

TEST(XyzReader, NonFiniteValuesAreDropped) {
  test::ScratchDir dir;
  const CloudLoad load = read_cloud(write_file(dir / "n.xyz", "1 2 3\nnan 1 1\n4 5 6\n"));
  EXPECT_EQ(load.points_read, 3u);
  EXPECT_EQ(load.dropped_nonfinite, 1u);
  EXPECT_EQ(load.cloud.size(), 2u);
}

void expect_bad_xyz(const std::string& text, std::initializer_list<std::string> pieces) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "bad.xyz", text);
  expect_error<InputError>([&] { read_cloud(path); }, pieces);
}

TEST(XyzMalformed, TooFewColumns) { expect_bad_xyz("1 2 3\n4 5\n", {"bad.xyz", "line 2", "at least 3 values, found 2"}); }
TEST(XyzMalformed, NonNumeric) { expect_bad_xyz("1 2 3\n4 five 6\n", {"line 2", "column 2 (y): 'five' is not a number"}); }
TEST(XyzMalformed, EmptyCsvField) { expect_bad_xyz("1,,3\n", {"line 1", "column 2 (y): '' is not a number"}); }
TEST(XyzMalformed, HeaderWithoutZ) { expect_bad_xyz("x y intensity\n1 2 3\n", {"line 1", "no column named 'z'"}); }
TEST(XyzMalformed, HeaderMissingColumnOnALine) {
  expect_bad_xyz("a,b,x,y,z\n1,2,3,4,5\n1,2,3,4\n", {"line 3", "at least 5 values, found 4"});
}
TEST(XyzMalformed, OnlyCommentsIsNoFinitePoints) { expect_bad_xyz("# nothing\n\n", {"bad.xyz", "no finite points"}); }

}  // namespace
}  // namespace aimpath::io
