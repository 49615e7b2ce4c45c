// What hostile input does to the `aimpath` command, end to end: outputs that are devices,
// inputs or nothing; stdout that cannot be written; values that would allocate without
// bound, loop without end or give a wrong answer silently; input faults that must not be
// "internal error"; and messages that must not echo what they quote in full or raw.
// Every case runs the built binary on a small generated scene whose answers are known.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "aimpath/core/types.hpp"
#include "cli_fixture.hpp"

namespace aimpath {
namespace {

namespace fs = std::filesystem;

using testing_cli::CliFixture;
using testing_cli::Outcome;
using testing_cli::slurp;
using testing_cli::spit;

// A flat bottom z = -1 sampled every 5 cm over x, y in [0, 1] (ascii PLY, 441 points),
// and two rays from the origin onto it: a flat plan 0.4 m long.
class HostileCli : public CliFixture {
 protected:
  void SetUp() override {
    CliFixture::SetUp();
    std::ostringstream ply;
    ply << "ply\nformat ascii 1.0\nelement vertex 441\nproperty double x\nproperty double y\nproperty double z\n"
           "end_header\n";
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; j <= 20; ++j) ply << 0.05 * i << ' ' << 0.05 * j << " -1\n";
    spit(path("bottom.ply"), ply.str());
    spit(path("targets.json"), targets({{0.3, 0.5, -1.0}, {0.7, 0.5, -1.0}}));
  }
  // Rays from the origin towards the given points.
  static std::string targets(const std::vector<Vec3>& points) {
    nlohmann::json rays = nlohmann::json::array();
    for (const Vec3& p : points)
      rays.push_back({{"origin", {0.0, 0.0, 0.0}}, {"direction", {p.x(), p.y(), p.z()}}});
    return nlohmann::json{{"rays", rays}}.dump();
  }
  // A flat plan, its smoothing and timing: the documents later stages read.
  void make_plan() {
    const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                           "flat", "--step", "0.02", "-o", path("traj.json")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  void make_timed() {
    make_plan();
    const Outcome r = run({"smooth", path("traj.json"), "--speed", "0.05", "-o", path("timed.json")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
};

// ---- outputs ----

// The memory device (1, minor) as a node in the test folder, so that a writer that replaced
// devices replaces this one and not the system's; /dev/<name> where the test may not make
// device nodes (not root: renaming over /dev/null then fails anyway).
std::string device(const fs::path& dir, const char* name, unsigned minor) {
  const fs::path node = dir / name;
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, minor)) == 0) return node.string();
  return "/dev/" + std::string(name);
}

TEST_F(HostileCli, OutputIntoADeviceWritesIntoItAndLeavesItADevice) {
  // Renaming over /dev/null would replace the device (as root) or fail (as anyone else):
  // the bytes are written into it instead, and it stays a character device.
  const std::string null = device(dir_, "null", 3);
  const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                         "flat", "-o", null});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::stat(null.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

TEST_F(HostileCli, OutputIntoAFullDeviceIsExit4) {
  const std::string full = device(dir_, "full", 7);
  const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                         "flat", "-o", full});
  expect_error(r, 4, full + ": write failed");
}

TEST_F(HostileCli, OutputThatIsAnInputIsAUsageErrorNamingBoth) {
  const std::string before = slurp(path("bottom.ply"));
  // The same file by another spelling and by a hard link: compared by device and inode.
  fs::create_hard_link(path("bottom.ply"), path("link.ply"));
  for (const std::string& out : {path("bottom.ply"), (dir_ / "." / "bottom.ply").string(), path("link.ply")}) {
    SCOPED_TRACE(out);
    const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                           "flat", "-o", out});
    expect_error(r, 2, "is the input --surface");
    EXPECT_NE(r.err.find("-o '" + out + "'"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(path("bottom.ply")), before);
  const Outcome mesh = run({"mesh", path("bottom.ply"), "-o", path("bottom.ply")});
  expect_error(mesh, 2, "is the input CLOUD");
  const Outcome same = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                            "flat", "-o", path("t.json"), "--csv", path("t.json")});
  expect_error(same, 2, "is the same file as -o");
  EXPECT_EQ(slurp(path("bottom.ply")), before);
}

TEST_F(HostileCli, EmptyOutputNameIsAUsageError) {
  const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                         "flat", "-o", ""});
  expect_error(r, 2, "expected a file name to write");
  make_plan();
  expect_error(run({"smooth", path("traj.json"), "--speed", "0.05", "-o", "x.json", "--csv", ""}), 2,
               "expected a file name to write");
}

TEST_F(HostileCli, FailedWriteToStdoutIsExit4) {
  const Outcome r = wait(start({"plane", path("bottom.ply")}, "full", "/dev/full"));
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("stdout: write failed"), std::string::npos) << r.err;
  const Outcome help = wait(start({"--help"}, "help", "/dev/full"));
  EXPECT_EQ(help.exit_code, 4) << help.err;
}

TEST_F(HostileCli, UnopenableFilesSayWhy) {
  const std::string long_name(300, 'a');
  expect_error(run({"plane", path(long_name + ".ply")}), 4, "a name in the path is longer than 255 bytes");
  std::string deep = dir_.string();
  while (deep.size() < 5000) deep += "/abcdefgh";
  expect_error(run({"plane", deep + ".ply"}), 4, "the path is longer than 4095 bytes");
  fs::create_symlink(path("loop_b.ply"), path("loop_a.ply"));
  fs::create_symlink(path("loop_a.ply"), path("loop_b.ply"));
  expect_error(run({"plane", path("loop_a.ply")}), 4, "symbolic-link loop");
  expect_error(run({"plane", path("missing.ply")}), 4, "no such file");
  // The same reasons for an output.
  make_plan();
  expect_error(run({"smooth", path("traj.json"), "--speed", "0.05", "-o", path(long_name + ".json")}), 4,
               "a name in the path is longer than 255 bytes");
  expect_error(run({"smooth", path("traj.json"), "--speed", "0.05", "-o", path("loop_a.ply")}), 4,
               "symbolic-link loop");
}

TEST_F(HostileCli, OutputThroughASymlinkKeepsTheLink) {
  make_plan();
  spit(path("real.json"), "old");
  fs::create_symlink(path("real.json"), path("link.json"));
  const Outcome r = run({"smooth", path("traj.json"), "--speed", "0.05", "-o", path("link.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(path("link.json")));
  EXPECT_NE(slurp(path("real.json")).find("aimpath.timed/1"), std::string::npos);
}

// ---- bounds before allocating, and hangs ----

TEST_F(HostileCli, FlatStepThatWouldMakeMillionsOfPointsIsRefusedAtOnce) {
  // 0.4 m at 1e-7 m is 4 million points; at 1e-308 the count overflows (it was ignored).
  for (const std::string step : {"1e-7", "1e-308"}) {
    SCOPED_TRACE(step);
    const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                           "flat", "--step", step, "-o", path("t.json")});
    expect_error(r, 3, "a trajectory may hold");
    EXPECT_NE(r.err.find("flat: step " + step.substr(0, 1)), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("t.json")));
  }
}

TEST_F(HostileCli, TemplateOverManyTargetsIsRefusedBeforeAllocating) {
  // 10^5 rays, each segment 1 cm at the default step 1 cm: fine each, too many together
  // with a step of 1e-4 (10^7 points).
  std::vector<Vec3> points;
  for (int i = 0; i < 100000; ++i) points.push_back({0.2 + 0.6 * (i % 2), 0.5, -1.0});
  spit(path("many.json"), targets(points));
  const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("many.json"), "--mode",
                         "template", "--template", "0", "--step", "1e-4", "-o", path("t.json")});
  expect_error(r, 3, "template: 100000 targets");
}

TEST_F(HostileCli, PlyElementOfAMillionMillionEmptyItemsIsRefused) {
  spit(path("empty_items.ply"),
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element junk 1000000000000\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  expect_error(run({"plane", path("empty_items.ply")}), 3, "declares 1000000000000 items but no properties");
}

TEST_F(HostileCli, SmoothingToleranceBelowAMicrometreIsRefused) {
  make_plan();
  expect_error(run({"smooth", path("traj.json"), "--speed", "0.05", "--tolerance", "1e-15", "-o", path("t.json")}),
               3, "smoothing tolerance 1e-15 m: below 1e-06 m");
}

TEST_F(HostileCli, PositionsFarOutsideAnyVehicleAreRefused) {
  make_plan();
  auto doc = nlohmann::json::parse(slurp(path("traj.json")));
  // -9223372036854775809 is one below the int64 range: JSON reads it as a double.
  const std::string text = doc.dump();
  const std::string key = "\"p\":[";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const auto comma = text.find(',', at + key.size());
  const auto comma2 = text.find(',', comma + 1);
  for (const std::string y : {"-9223372036854775809", "1e308"}) {
    SCOPED_TRACE(y);
    spit(path("far.json"), text.substr(0, comma + 1) + y + text.substr(comma2));
    expect_error(run({"smooth", path("far.json"), "--speed", "0.05", "-o", path("t.json")}), 3,
                 "points[0].p: y = ");
    expect_error(run({"reach", path("far.json")}), 3, "farther than 100000 m from the vehicle");
  }
}

TEST_F(HostileCli, TimedRateOfAMegahertzIsRefused) {
  make_timed();
  auto doc = nlohmann::json::parse(slurp(path("timed.json")));
  doc["rate_hz"] = 1e6;
  spit(path("fast.json"), doc.dump());
  expect_error(run({"ik", path("fast.json"), "--slow-down", "-o", path("j.json")}), 3,
               "rate_hz: expected a rate > 0 and at most 10000 Hz, found 1e+06");
}

// ---- wrong results accepted silently ----

TEST_F(HostileCli, AccelerationTooSmallToMoveIsRefused) {
  // At 5e-324 m/s² the speeds underflow to 0: the path would take forever, not 0 s.
  make_plan();
  const Outcome r = run({"smooth", path("traj.json"), "--speed", "0.05", "--accel", "5e-324", "-o", path("t.json")});
  expect_error(r, 3, "acceleration 4.94066e-324 m/s^2");
  EXPECT_NE(r.err.find("takes inf s"), std::string::npos) << r.err;
}

TEST_F(HostileCli, FlatTargetFarOutsideTheScanIsRefused) {
  // A ray from z = 0 falling 1 mm per metre meets z = -1 about 1000 m away; the scan is
  // 1.4 m across.
  spit(path("far_targets.json"), targets({{0.3, 0.5, -1.0}, {1.0, 0.0, -0.001}}));
  const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("far_targets.json"), "--mode",
                         "flat", "-o", path("t.json")});
  expect_error(r, 5, "target 2: meets the fitted plane at (1000.000, 0.000, -1.000), 999.000 m outside the scan");
}

// ---- input faults are not internal errors; what messages quote is cut and escaped ----

TEST_F(HostileCli, SendOfAFolderIsExit4) {
  fs::create_directory(path("folder"));
  expect_error(run({"send", path("folder"), "--to", "127.0.0.1:9"}), 4, "is a folder, not a file");
}

TEST_F(HostileCli, UrdfNameThatIsNotUtf8IsExit3Escaped) {
  make_timed();
  std::string urdf = slurp(fs::path(AIMPATH_SOURCE_DIR) / "data/arms/paper_5dof.urdf");
  const auto at = urdf.find("<joint name=\"waist\"");
  ASSERT_NE(at, std::string::npos);
  urdf.replace(at, 19, "<joint name=\"wa\xffist\"");
  spit(path("bad.urdf"), urdf);
  const Outcome r = run({"ik", path("timed.json"), "--arm", path("bad.urdf"), "-o", path("j.json")});
  expect_error(r, 3, "joint name 'wa\\xffist' is not valid UTF-8");
  EXPECT_FALSE(fs::exists(path("j.json")));
}

TEST_F(HostileCli, HugeNumbersAndRawBytesAreCutAndEscapedInMessages) {
  // A 10^6-digit number in a targets file.
  spit(path("digits.json"), "{\"rays\":[{\"origin\":[" + std::string(1000000, '9') + ",0,0]}]}");
  Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("digits.json"), "-o", path("t.json")});
  EXPECT_EQ(r.exit_code, 3) << r.err.substr(0, 300);
  EXPECT_LT(r.err.size(), 400u) << r.err.substr(0, 300);
  EXPECT_NE(r.err.find("(1000000 bytes)"), std::string::npos) << r.err.substr(0, 300);
  // Raw bytes in a template points CSV: escaped, one valid line.
  spit(path("bytes.csv"), "x,y\n0,0\n1,\xff\xfe\x01zz\n");
  r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode", "template",
           "--template-points", path("bytes.csv"), "-o", path("t.json")});
  expect_error(r, 3, "found '\\xff\\xfe\\x01zz'");
  // A CLI value: cut by the message's last defence.
  r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--step",
           std::string(100000, '7') + "x", "-o", path("t.json")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_LT(r.err.size(), 2100u);
}

// ---- frames ----

// Meshing is the same in any frame the scan is brought into: the sensor's origin moves
// with the points (it stayed at V's origin, and the depth-discontinuity test, judging
// from the wrong place, cut the table scan into more pieces).
TEST_F(HostileCli, OrganizedMeshingOfARealScanIsTheSameInAnyFrame) {
  const std::string scan = std::string(AIMPATH_REAL_DATA) + "/table_scene_mug_stereo_textured.pcd";
  const auto stats = [&](const std::vector<std::string>& extra, const std::string& out) {
    std::vector<std::string> args{"mesh", scan, "-o", path(out), "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome r = run(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? nlohmann::json::parse(r.out).at("stats") : nlohmann::json();
  };
  const nlohmann::json as_is = stats({}, "a.ply");
  ASSERT_FALSE(as_is.is_null());
  for (const std::string transform : {"optical", "0.3 0 -0.9 180 0 0", "1 0 0 0.5  0 1 0 0  0 0 1 0  0 0 0 1"}) {
    SCOPED_TRACE(transform);
    const nlohmann::json moved = stats({"--transform", transform}, "b.ply");
    ASSERT_FALSE(moved.is_null());
    EXPECT_EQ(moved.at("triangles"), as_is.at("triangles"));
    EXPECT_EQ(moved.at("boundary_loops"), as_is.at("boundary_loops"));
  }
}

// Rays given in the scan's frame move with it: the plan is the vehicle-frame plan moved by
// the same transform.
TEST_F(HostileCli, TargetsInTheScanFrameMoveWithTheScan) {
  make_plan();
  const auto a = nlohmann::json::parse(slurp(path("traj.json")));
  // X_VS: 1 m ahead, 2 m left, turned 90 degrees left (x -> y, y -> -x).
  const Outcome r = run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode",
                         "flat", "--step", "0.02", "--transform", "1 2 0 0 0 90", "--targets-frame", "scan", "-o",
                         path("moved.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto b = nlohmann::json::parse(slurp(path("moved.json")));
  ASSERT_EQ(a.at("points").size(), b.at("points").size());
  for (std::size_t k = 0; k < a.at("points").size(); ++k) {
    const auto& pa = a.at("points")[k].at("p");
    const auto& pb = b.at("points")[k].at("p");
    EXPECT_NEAR(pb[0].get<double>(), 1.0 - pa[1].get<double>(), 1e-9);
    EXPECT_NEAR(pb[1].get<double>(), 2.0 + pa[0].get<double>(), 1e-9);
    EXPECT_NEAR(pb[2].get<double>(), pa[2].get<double>(), 1e-9);
  }
  // Without a transform there is no scan frame to speak of.
  expect_error(run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--targets-frame",
                    "scan", "-o", path("x.json")}),
               2, "--targets-frame scan");
}

// --level turns the fitted plane's normal onto the vertical: the table scan, recorded by a
// camera looking down at it, in the optical frame, levelled, has the plane normal (0, 0, -1)
// (m points from V's origin, the camera, down to the table) and the camera above it.
TEST_F(HostileCli, LevelledRealScanHasAHorizontalPlaneBelowTheSensor) {
  const std::string scan = std::string(AIMPATH_REAL_DATA) + "/table_scene_mug_stereo_textured.pcd";
  const Outcome tilted = run({"plane", scan, "--transform", "optical"});
  ASSERT_EQ(tilted.exit_code, 0) << tilted.err;
  const auto m0 = nlohmann::json::parse(tilted.out).at("normal");
  EXPECT_GT(std::abs(m0[0].get<double>()), 0.1);  // as recorded: the camera looks down at a slant
  const Outcome level = run({"plane", scan, "--transform", "optical", "--level"});
  ASSERT_EQ(level.exit_code, 0) << level.err;
  const auto fit = nlohmann::json::parse(level.out);
  // The same RANSAC on rotated points: the same plane, rotated, to rounding.
  EXPECT_NEAR(fit.at("normal")[0].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(fit.at("normal")[1].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(fit.at("normal")[2].get<double>(), -1.0, 1e-6);
  EXPECT_NEAR(fit.at("rms").get<double>(), nlohmann::json::parse(tilted.out).at("rms").get<double>(), 1e-6);
  // Meshing is unchanged by the rotation (the sensor turns with the points).
  const Outcome a = run({"mesh", scan, "-o", path("a.ply"), "--json"});
  const Outcome b = run({"mesh", scan, "-o", path("b.ply"), "--json", "--transform", "optical", "--level"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(nlohmann::json::parse(a.out).at("stats").at("triangles"),
            nlohmann::json::parse(b.out).at("stats").at("triangles"));
  EXPECT_EQ(nlohmann::json::parse(a.out).at("stats").at("boundary_loops"),
            nlohmann::json::parse(b.out).at("stats").at("boundary_loops"));
}

}  // namespace
}  // namespace aimpath
