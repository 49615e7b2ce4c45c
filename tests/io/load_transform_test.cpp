// The load-time transform: parsing (4x4, names), rejection of non-rigid matrices, and that
// readers apply it to points and normals.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aimpath/core/geometry.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "io_test_util.hpp"

namespace aimpath::io {
namespace {

using test::expect_error;
using test::write_file;

// A rotation of 30° about (1, 2, 2)/3 and a translation, printed with 17 digits.
Iso3 sample_pose() {
  Iso3 X = Iso3::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI / 6.0, Vec3(1, 2, 2).normalized()).toRotationMatrix();
  X.translation() = Vec3(0.5, -1.25, 3.0);
  return X;
}

std::string row_major_text(const Iso3& X) {
  std::string s;
  char buf[40];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, "%.17g%s", X.matrix()(r, c), r == 3 && c == 3 ? "" : (c == 3 ? ", " : " "));
      s += buf;
    }
  return s;
}

TEST(LoadTransform, MatrixTextRoundTrips) {
  const Iso3 X = sample_pose();
  const Iso3 parsed = parse_load_transform(row_major_text(X), "--transform");
  EXPECT_TRUE(parsed.isApprox(X, 1e-15));
}

TEST(LoadTransform, NamedConversions) {
  const Vec3 p(1, 2, 3);
  EXPECT_EQ(named_frame_conversion("ned", "--frame") * p, Vec3(1, -2, -3));
  EXPECT_EQ(named_frame_conversion("FRD", "--frame") * p, Vec3(1, -2, -3));
  EXPECT_EQ(parse_load_transform(" identity ", "--frame") * p, p);
  // z down becomes z up and the result is still right-handed.
  EXPECT_DOUBLE_EQ(named_frame_conversion("ned", "--frame").linear().determinant(), 1.0);
  expect_error<InputError>([] { named_frame_conversion("enu-ish", "--frame"); },
                           {"--frame", "unknown frame conversion 'enu-ish'", "identity, ned, frd"});
}

TEST(LoadTransform, RejectsNonRigidMatrices) {
  std::array<double, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_NO_THROW(rigid_from_row_major(m, "T"));
  auto scaled = m;
  scaled[0] = 1.01;
  expect_error<InputError>([&] { rigid_from_row_major(scaled, "--transform"); }, {"--transform", "not orthonormal"});
  auto nearly = m;
  nearly[1] = 1e-7;  // within the tolerance a printed rotation needs
  EXPECT_NO_THROW(rigid_from_row_major(nearly, "T"));
  auto sheared = m;
  sheared[1] = 1e-4;
  expect_error<InputError>([&] { rigid_from_row_major(sheared, "T"); }, {"not orthonormal"});
  auto projective = m;
  projective[12] = 0.1;
  expect_error<InputError>([&] { rigid_from_row_major(projective, "T"); }, {"last row", "0 0 0 1"});
  auto mirror = m;
  mirror[10] = -1;
  expect_error<InputError>([&] { rigid_from_row_major(mirror, "T"); }, {"reflection"});
  auto nan = m;
  nan[3] = std::nan("");
  expect_error<InputError>([&] { rigid_from_row_major(nan, "T"); }, {"entry 4 is not finite"});
}

TEST(LoadTransform, ParseErrors) {
  expect_error<InputError>([] { parse_rigid_matrix("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0", "--transform"); },
                           {"--transform", "expected 16 numbers", "found 15"});
  expect_error<InputError>([] { parse_rigid_matrix("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 one", "--transform"); },
                           {"entry 16: 'one' is not a number"});
}

TEST(LoadTransform, CloudLoadedWithNedHasYAndZNegated) {
  test::ScratchDir dir;
  const auto path = write_file(dir / "c.xyz", "1 2 3\n-4 5.5 -6\n");
  const CloudLoad plain = read_cloud(path);
  LoadOptions ned;
  ned.X_VS = named_frame_conversion("ned", "--frame");
  const CloudLoad turned = read_cloud(path, ned);
  ASSERT_EQ(turned.cloud.size(), plain.cloud.size());
  for (std::size_t i = 0; i < plain.cloud.size(); ++i) {
    const Vec3& p = plain.cloud.points[i];
    EXPECT_EQ(turned.cloud.points[i], Vec3(p.x(), -p.y(), -p.z()));
  }
}

TEST(LoadTransform, MatrixLoadEqualsApplyingTheMatrix) {
  test::ScratchDir dir;
  // An organized cloud with a NaN: the NaN stays NaN, the rest move.
  PointCloud cloud;
  cloud.width = 3;
  cloud.height = 2;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int i = 0; i < 6; ++i) cloud.points.emplace_back(u(rng), u(rng), u(rng));
  cloud.points[4] = Vec3::Constant(std::nan(""));
  write_ply(dir / "g.ply", cloud);
  const Iso3 X = sample_pose();
  LoadOptions options;
  options.X_VS = parse_rigid_matrix(row_major_text(X), "--transform");
  const CloudLoad load = read_cloud(dir / "g.ply", options);
  ASSERT_EQ(load.cloud.size(), 6u);
  constexpr double kTol = 1e-12;  // |p| ~ 10 and one 4x4 product in double
  for (std::size_t i = 0; i < 6; ++i) {
    if (i == 4) {
      EXPECT_TRUE(load.cloud.points[i].array().isNaN().all());
      continue;
    }
    EXPECT_LT((load.cloud.points[i] - X * cloud.points[i]).norm(), kTol);
  }
}

TEST(LoadTransform, MeshNormalsAreRotatedNotTranslated) {
  test::ScratchDir dir;
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  mesh.faces = {{0, 1, 2}};
  mesh.vertex_normals.assign(3, Vec3::UnitZ());
  write_ply(dir / "m.ply", mesh);
  const Iso3 X = sample_pose();
  LoadOptions options;
  options.X_VS = X;
  const MeshLoad load = read_mesh(dir / "m.ply", options);
  constexpr double kTol = 1e-14;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT((load.mesh.vertices[i] - X * mesh.vertices[i]).norm(), kTol);
    EXPECT_LT((load.mesh.vertex_normals[i] - X.linear() * Vec3::UnitZ()).norm(), kTol);
  }
}

// REP-103 camera optical frame: z forward, x right, y down; the vehicle: x forward, y left,
// z up. A point 2 m in front of the camera, 1 m right and 0.5 m down.
TEST(LoadTransform, OpticalFrameIsZForwardXRightYDown) {
  const Iso3 X = parse_load_transform("Optical", "--transform");
  EXPECT_EQ(X * Vec3(1.0, 0.5, 2.0), Vec3(2.0, -1.0, -0.5));
  EXPECT_DOUBLE_EQ(X.linear().determinant(), 1.0);
  EXPECT_EQ(X.translation(), Vec3::Zero());
}

// "x y z roll pitch yaw", metres and degrees, R = Rz(yaw) Ry(pitch) Rx(roll) as --mount.
TEST(LoadTransform, SixNumbersArePositionAndRollPitchYawInDegrees) {
  const Vec3 p(1.0, 2.0, 3.0);
  EXPECT_TRUE((parse_load_transform("0 0 0 0 0 90", "T") * p).isApprox(Vec3(-2.0, 1.0, 3.0), 1e-15));
  EXPECT_TRUE((parse_load_transform("0 0 0 90 0 0", "T") * p).isApprox(Vec3(1.0, -3.0, 2.0), 1e-15));
  EXPECT_TRUE((parse_load_transform("0 0 0 0 90 0", "T") * p).isApprox(Vec3(3.0, 2.0, -1.0), 1e-15));
  EXPECT_EQ(parse_load_transform("0.5,-1,2 0 0 0", "T") * Vec3::Zero(), Vec3(0.5, -1.0, 2.0));
  // Fixed axes: roll first, then pitch, then yaw; the same as the 4x4 written out.
  const Iso3 X = parse_load_transform("0.3 0 -0.9 30 -20 45", "T");
  const Iso3 by_hand = pose_from_xyz_rpy_deg(0.3, 0.0, -0.9, 30.0, -20.0, 45.0);
  EXPECT_TRUE(X.isApprox(by_hand, 1e-15));
  const Mat3 R = (Eigen::AngleAxisd(M_PI / 4, Vec3::UnitZ()) * Eigen::AngleAxisd(-M_PI / 9, Vec3::UnitY()) *
                  Eigen::AngleAxisd(M_PI / 6, Vec3::UnitX()))
                     .toRotationMatrix();
  EXPECT_TRUE(X.linear().isApprox(R, 1e-15));
  expect_error<InputError>([] { parse_load_transform("0 0 0 0 0 nan", "--transform"); },
                           {"--transform", "yaw", "not a finite number"});
  expect_error<InputError>([] { parse_load_transform("1 2 3 4 5", "--transform"); },
                           {"--transform", "expected 6 numbers", "or 16", "found 5"});
}

// The sensor's origin is where the file says (PCD VIEWPOINT) and moves with the points.
TEST(LoadTransform, SensorOriginMovesWithTheCloud) {
  test::ScratchDir dir;
  const auto file = write_file(dir / "v.pcd",
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\n"
                               "HEIGHT 1\nVIEWPOINT 1 2 3 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 5\n1 0 5\n");
  EXPECT_EQ(read_cloud(file).cloud.sensor_V, Vec3(1, 2, 3));
  LoadOptions options;
  options.X_VS = parse_load_transform("optical", "T");
  const CloudLoad moved = read_cloud(file, options);
  EXPECT_EQ(moved.cloud.sensor_V, Vec3(3, -1, -2));
  EXPECT_EQ(moved.cloud.points[0], Vec3(5, 0, 0));
  // A file without a viewpoint: the sensor at the origin of its frame.
  const auto plain = write_file(dir / "p.xyz", "0 0 5\n1 0 5\n0 1 5\n");
  options.X_VS = parse_load_transform("0.3 0 -0.9 180 0 0", "T");
  EXPECT_TRUE(read_cloud(plain, options).cloud.sensor_V.isApprox(Vec3(0.3, 0, -0.9), 1e-15));
  expect_error<InputError>(
      [&] {
        read_cloud(write_file(dir / "bad.pcd",
                              "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                              "HEIGHT 1\nVIEWPOINT 0 0 nan 1 0 0 0\nPOINTS 1\nDATA ascii\n0 0 5\n"));
      },
      {"bad.pcd", "line 8", "VIEWPOINT: 'nan' is not a finite number"});
}

}  // namespace
}  // namespace aimpath::io
