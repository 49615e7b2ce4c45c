// PCD reader: ascii, binary and binary_compressed built by hand (the compressed one with
// liblzf, laid out field by field as PCL writes it), organized clouds, and every
// malformed-input case.
#include <gtest/gtest.h>
#include <liblzf/lzf.h>

#include <cmath>
#include <limits>

#include "aimpath/io/cloud_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::expect_error;
using test::put;
using test::write_file;

const float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(PcdReader, AsciiSkipsExtraFieldsIncludingMultiValueOnes) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "a.pcd",
                               "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
                               "FIELDS rgb x hist y z curvature\nSIZE 4 4 4 8 4 4\nTYPE U F F F F F\n"
                               "COUNT 1 1 3 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n"
                               "DATA ascii\n"
                               "4278190080 1 0.1 0.2 0.3 2 3 0.5\n\n"
                               "0 -1.5 0 0 0 2.5e3 -3 0.5\n7 4 1 1 1 5 6 0\n");
  const CloudLoad load = read_cloud(path);
  ASSERT_EQ(load.cloud.size(), 3u);
  EXPECT_EQ(load.cloud.points[0], Vec3(1, 2, 3));
  EXPECT_EQ(load.cloud.points[1], Vec3(-1.5, 2500, -3));
  EXPECT_EQ(load.cloud.points[2], Vec3(4, 5, 6));
  EXPECT_TRUE(load.warnings.empty());
}

// x, y, z as float, double and int16 with an rgba and a padding field between them.
std::string binary_header(const std::string& data, std::uint64_t width, std::uint64_t height) {
  return "VERSION 0.7\nFIELDS x _ y rgba z\nSIZE 4 2 8 4 2\nTYPE F U F U I\nCOUNT 1 1 1 1 1\nWIDTH " +
         std::to_string(width) + "\nHEIGHT " + std::to_string(height) + "\nPOINTS " +
         std::to_string(width * height) + "\nDATA " + data + "\n";
}

const std::vector<Vec3> kPoints{{1.5, -2.25, 3}, {0.125, 1e10, -7}, {kNaN, 0, 0}, {-4, 0.5, 12}, {9, 8, 7}, {2, 2, 2}};

TEST(PcdReader, BinaryPointByPointOrganizedKeepsNaNInPlace) {
  test::ScratchDir dir;
  std::string text = binary_header("binary", 3, 2);
  for (const Vec3& p : kPoints) {
    put<float>(text, static_cast<float>(p.x()));
    put<std::uint16_t>(text, 0xBEEF);
    put<double>(text, p.y());
    put<std::uint32_t>(text, 0xFF00FF00u);
    put<std::int16_t>(text, static_cast<std::int16_t>(p.z()));
  }
  const CloudLoad load = read_cloud(write_file(dir / "b.pcd", text));
  EXPECT_TRUE(load.cloud.organized());
  EXPECT_EQ(load.cloud.width, 3u);
  EXPECT_EQ(load.cloud.height, 2u);
  ASSERT_EQ(load.cloud.size(), 6u);
  EXPECT_EQ(load.invalid_kept, 1u);
  EXPECT_EQ(load.dropped_nonfinite, 0u);
  EXPECT_TRUE(load.cloud.points[2].array().isNaN().all());
  for (std::size_t i : {0u, 1u, 3u, 4u, 5u}) EXPECT_EQ(load.cloud.points[i], kPoints[i]);
  ASSERT_EQ(load.warnings.size(), 1u);
  EXPECT_NE(load.warnings[0].find("1 of 6 points of the organized 3x2 grid"), std::string::npos);
}

// The uncompressed block PCL's binary_compressed holds: every field's values in turn.
std::string soa_block(const std::vector<Vec3>& pts) {
  std::string b;
  for (const Vec3& p : pts) put<float>(b, static_cast<float>(p.x()));
  for (std::size_t i = 0; i < pts.size(); ++i) put<std::uint16_t>(b, 0xBEEF);
  for (const Vec3& p : pts) put<double>(b, p.y());
  for (std::size_t i = 0; i < pts.size(); ++i) put<std::uint32_t>(b, 0xFF00FF00u);
  for (const Vec3& p : pts) put<std::int16_t>(b, static_cast<std::int16_t>(p.z()));
  return b;
}

std::string compressed_file(const std::vector<Vec3>& pts, int width, int height) {
  const std::string raw = soa_block(pts);
  std::string packed(raw.size() * 2 + 64, '\0');
  const unsigned n = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                                  static_cast<unsigned>(packed.size()));
  EXPECT_GT(n, 0u);
  packed.resize(n);
  std::string text = binary_header("binary_compressed", width, height);
  put<std::uint32_t>(text, n);
  put<std::uint32_t>(text, static_cast<std::uint32_t>(raw.size()));
  return text + packed;
}

TEST(PcdReader, BinaryCompressedIsFieldByField) {
  test::ScratchDir dir;
  const CloudLoad load = read_cloud(write_file(dir / "c.pcd", compressed_file(kPoints, 6, 1)));
  EXPECT_FALSE(load.cloud.organized());
  EXPECT_EQ(load.points_read, 6u);
  EXPECT_EQ(load.dropped_nonfinite, 1u);
  ASSERT_EQ(load.cloud.size(), 5u);
  EXPECT_EQ(load.cloud.points[0], kPoints[0]);
  EXPECT_EQ(load.cloud.points[1], kPoints[1]);
  EXPECT_EQ(load.cloud.points[2], kPoints[3]);
  EXPECT_EQ(load.cloud.points[4], kPoints[5]);
}

TEST(PcdReader, BinaryCompressedOrganized) {
  test::ScratchDir dir;
  const CloudLoad load = read_cloud(write_file(dir / "c.pcd", compressed_file(kPoints, 2, 3)));
  EXPECT_EQ(load.cloud.width, 2u);
  EXPECT_EQ(load.cloud.height, 3u);
  EXPECT_EQ(load.invalid_kept, 1u);
  EXPECT_EQ(load.cloud.points[3], kPoints[3]);
}

// ---- malformed input ----

void expect_bad_pcd(const std::string& text, std::initializer_list<std::string> pieces) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "bad.pcd", text);
  expect_error<InputError>([&] { read_cloud(path); }, pieces);
}

const std::string kAsciiHead = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n";

TEST(PcdMalformed, MissingZField) {
  expect_bad_pcd("FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n", {"bad.pcd", "line 5", "no 'z' field"});
}
TEST(PcdMalformed, SizeCountMismatch) {
  expect_bad_pcd("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
                 {"line 2", "SIZE lists 2 values for 3 FIELDS"});
}
TEST(PcdMalformed, UnknownType) {
  expect_bad_pcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F D\nWIDTH 1\nDATA ascii\n1 2 3\n", {"line 3", "TYPE 'D'"});
}
TEST(PcdMalformed, TypeSizeCombination) {
  expect_bad_pcd("FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", {"line 3", "with SIZE 2"});
}
TEST(PcdMalformed, WidthTimesHeightIsNotPoints) {
  expect_bad_pcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4\nHEIGHT 2\nPOINTS 7\nDATA ascii\n",
                 {"line 7", "4 x 2 = 8 but POINTS = 7"});
}
TEST(PcdMalformed, UnknownDataEncoding) {
  expect_bad_pcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA binary_compresed\n",
                 {"line 5", "unknown DATA encoding 'binary_compresed'"});
}
TEST(PcdMalformed, MisspelledKeyword) {
  expect_bad_pcd("FEILDS x y z\n", {"line 1", "unknown header keyword 'FEILDS'"});
}
TEST(PcdMalformed, NoDataLine) {
  expect_bad_pcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n", {"without a DATA line"});
}
TEST(PcdMalformed, AsciiFewerPointsThanDeclared) {
  expect_bad_pcd(kAsciiHead + "1.0 2.0 3.0\n\n\n\n", {"file ends after 1 of 2 points"});
}
TEST(PcdMalformed, AsciiWrongValueCount) {
  expect_bad_pcd(kAsciiHead + "1 2 3\n4 5 6 7\n", {"line 8", "point 1 of 2: expected 3 values, found 4"});
}
TEST(PcdMalformed, AsciiNonNumeric) {
  expect_bad_pcd(kAsciiHead + "1 2 3\n4 5 z6\n", {"line 8", "point 1 of 2: z = 'z6' is not a number"});
}
TEST(PcdMalformed, AsciiDeclaredCountTooLargeForTheFile) {
  expect_bad_pcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000000000\nDATA ascii\n1 2 3\n",
                 {"POINTS 100000000000 of 3 values cannot fit"});
}
TEST(PcdMalformed, BinaryTruncated) {
  std::string text = binary_header("binary", 6, 1);
  const std::size_t body = text.size();
  text += std::string(20 * 6 - 1, '\0');
  expect_bad_pcd(text, {"byte " + std::to_string(body), "need 120 bytes, but only 119 follow"});
}
TEST(PcdMalformed, CompressedSizeLargerThanFile) {
  std::string text = compressed_file(kPoints, 6, 1);
  text.pop_back();
  expect_bad_pcd(text, {"compressed size", "bytes follow (file truncated?)"});
}
TEST(PcdMalformed, UncompressedSizeDoesNotMatchPoints) {
  std::string text = compressed_file(kPoints, 6, 1);
  const std::size_t at = binary_header("binary_compressed", 6, 1).size() + 4;
  text[at] = static_cast<char>(text[at] + 1);  // 121 instead of 120
  expect_bad_pcd(text, {"byte " + std::to_string(at), "uncompressed size 121 does not match POINTS x point size = 6 x 20 = 120"});
}
TEST(PcdMalformed, BadLzfData) {
  std::string text = compressed_file(kPoints, 6, 1);
  const std::size_t data = binary_header("binary_compressed", 6, 1).size() + 8;
  // A back-reference as the very first token points before the start of the output.
  text[data] = static_cast<char>(0xE0);
  text[data + 1] = static_cast<char>(0xFF);
  text[data + 2] = static_cast<char>(0xFF);
  expect_bad_pcd(text, {"byte " + std::to_string(data), "bad LZF data"});
}
TEST(PcdMalformed, UncompressedSizeBeyondWhatLzfCanExpandTo) {
  std::string text = binary_header("binary_compressed", 100000, 1);
  put<std::uint32_t>(text, 4);
  put<std::uint32_t>(text, 100000 * 20);
  text += "abcd";
  expect_bad_pcd(text, {"more than LZF can expand 4 compressed bytes to"});
}
TEST(PcdMalformed, CompressedPointCountBeyondFourGigabytes) {
  // 2^40 points: POINTS x point size would wrap a 32-bit size; refused before any use.
  std::string text = binary_header("binary_compressed", 1 << 20, 1 << 20);
  put<std::uint32_t>(text, 4);
  put<std::uint32_t>(text, 0);
  text += "abcd";
  expect_bad_pcd(text, {"exceed what binary_compressed can hold"});
}
TEST(PcdMalformed, CompressedSizesCutOff) {
  expect_bad_pcd(binary_header("binary_compressed", 1, 1) + "abc", {"inside the compressed-data sizes"});
}

}  // namespace
}  // namespace aimpath::io
