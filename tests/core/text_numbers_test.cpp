#include "aimpath/core/text_numbers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "aimpath/core/error.hpp"

namespace aimpath {
namespace {

std::string error_of(auto&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TextNumbers, ListsSplitOnBlanksCommasAndSemicolons) {
  EXPECT_EQ(parse_number_list("0.3 0 -0.8", "--x"), (std::vector<double>{0.3, 0.0, -0.8}));
  EXPECT_EQ(parse_number_list(" 1,2;\t+3e-1\n", "--x"), (std::vector<double>{1.0, 2.0, 0.3}));
  EXPECT_TRUE(parse_number_list("  , ", "--x").empty());
  for (const char* bad : {"1 nan", "inf", "1e999", "0x1", "1.2.3", "1 two"}) {
    SCOPED_TRACE(bad);
    const std::string e = error_of([&] { parse_number_list(bad, "--bounds"); });
    EXPECT_EQ(e.rfind("--bounds: '", 0), 0u) << e;
    EXPECT_NE(e.find("is not a finite number"), std::string::npos) << e;
  }
  EXPECT_EQ(error_of([] { parse_number_list("1 two", "--current"); }), "--current: 'two' is not a finite number");
}

TEST(TextNumbers, PoseIsUrdfsRollPitchYawInDegrees) {
  // R = Rz(yaw)·Ry(pitch)·Rx(roll): a yaw of 90° alone turns x onto y.
  const Iso3 X = parse_xyz_rpy_deg("0.3, 0, -0.8, 0, 0, 90", "--mount");
  EXPECT_NEAR((X.translation() - Vec3(0.3, 0.0, -0.8)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((X.linear() * Vec3::UnitX() - Vec3::UnitY()).norm(), 0.0, 1e-15);
  // roll 180° (the default mount's waist pointing down) turns z onto −z and keeps x.
  const Iso3 R = parse_xyz_rpy_deg("0 0 0 180 0 0", "--mount");
  EXPECT_NEAR((R.linear() * Vec3::UnitZ() + Vec3::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((R.linear() * Vec3::UnitX() - Vec3::UnitX()).norm(), 0.0, 1e-15);
  // Roll and pitch together: the rotation built axis by axis in URDF's order, Ry·Rx.
  const Iso3 P = parse_xyz_rpy_deg("0 0 0 90 90 0", "m");
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitY()) * Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitX()))
          .toRotationMatrix();
  EXPECT_NEAR((P.linear() - expected).norm(), 0.0, 1e-15);
}

TEST(TextNumbers, PoseErrorsNameTheFieldAndTheCount) {
  EXPECT_EQ(error_of([] { parse_xyz_rpy_deg("1 2 3", "--mount"); }),
            "--mount: expected \"x y z roll pitch yaw\" (6 numbers: m, deg), found 3");
  EXPECT_EQ(error_of([] { parse_xyz_rpy_deg("1 2 3 4 nan 6", "--mount"); }),
            "--mount: pitch: 'nan' is not a finite number");
  EXPECT_EQ(error_of([] { parse_xyz_rpy_deg("", "mount"); }),
            "mount: expected \"x y z roll pitch yaw\" (6 numbers: m, deg), found 0");
}

}  // namespace
}  // namespace aimpath
