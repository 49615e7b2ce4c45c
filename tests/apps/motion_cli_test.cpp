// End-to-end tests of `aimpath smooth`, `aimpath ik` and `aimpath reach`: run the built
// binary on trajectories with known geometry (straight passes on a bottom plane in and out
// of the arm's reach) and on malformed input; check exit codes, the one-line error
// contract and that a failure writes nothing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "aimpath/path/trajectory.hpp"
#include "aimpath/path/trajectory_io.hpp"
#include "cli_fixture.hpp"

namespace aimpath {
namespace {

namespace fs = std::filesystem;

using testing_cli::Outcome;
using testing_cli::slurp;
using testing_cli::spit;

class MotionCliTest : public testing_cli::CliFixture {
 protected:
  // A straight pass on the bottom plane z = z, tool pointing down, written as TRAJ.json.
  std::string line_file(const std::string& name, Vec3 from, Vec3 to, int points = 30) {
    path::TrajectoryDocument doc;
    doc.surface.kind = path::SurfaceRecord::Kind::kPlane;
    doc.surface.plane.m = Vec3(0, 0, -1);
    doc.surface.plane.d = -from.z();
    doc.trajectory.targets = {from, to};
    for (int i = 0; i < points; ++i) {
      path::TrajectoryPoint p;
      p.p = from + (to - from) * (double(i) / std::max(1, points - 1));
      p.a = Vec3(0, 0, -1);
      doc.trajectory.points.push_back(p);
    }
    path::complete_frames(doc.trajectory);
    path::write_trajectory_json(path(name), doc);
    return path(name);
  }
};

TEST_F(MotionCliTest, SmoothIkAndReachOnAReachablePass) {
  const std::string traj = line_file("traj.json", Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45));
  Outcome r = run({"smooth", traj, "--speed", "0.05", "--accel", "0.1", "--rate", "50", "-o", path("timed.json"),
                   "--csv", path("timed.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("timing: "), std::string::npos);
  const nlohmann::json timed = nlohmann::json::parse(slurp(path("timed.json")));
  EXPECT_EQ(timed["format"], "aimpath.timed/1");
  EXPECT_EQ(timed["frame"], "vehicle");
  EXPECT_EQ(timed["rate_hz"], 50.0);
  const auto& samples = timed["samples"];
  ASSERT_GT(samples.size(), 2u);
  // Length 0.447 m at 0.05 m/s with 0.5 s ramps: 8.94 + 0.5 s.
  EXPECT_NEAR(timed["duration_s"].get<double>(), std::hypot(0.2, 0.4) / 0.05 + 0.5, 1e-2);
  for (std::size_t i = 1; i < samples.size(); ++i) {
    ASSERT_GT(samples[i]["t"].get<double>(), samples[i - 1]["t"].get<double>());
    EXPECT_LE(samples[i]["speed"].get<double>(), 0.05 + 1e-12);
  }
  EXPECT_EQ(slurp(path("timed.csv")).substr(0, 10), "t,s,px,py,");

  r = run({"ik", path("timed.json"), "-o", path("joints.json"), "--csv", path("joints.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("valid: "), std::string::npos);
  const nlohmann::json joints = nlohmann::json::parse(slurp(path("joints.json")));
  EXPECT_EQ(joints["format"], "aimpath.joints/1");
  EXPECT_EQ(joints["task"], "position+approach");
  ASSERT_EQ(joints["joints"].size(), 5u);
  EXPECT_EQ(joints["joints"][0]["name"], "waist");
  ASSERT_EQ(joints["samples"].size(), samples.size());
  EXPECT_LT(joints["max_position_error_m"].get<double>(), 1e-4);
  for (const auto& s : joints["samples"]) {
    EXPECT_EQ(s["q"].size(), 5u);
    EXPECT_EQ(s["qd"].size(), 5u);
    EXPECT_EQ(s["qdd"].size(), 5u);
  }
  EXPECT_EQ(slurp(path("joints.csv")).substr(0, 10), "t,q_waist,");

  // Starting where the arm is: its current joints are the first sample's.
  std::string current;
  for (const auto& q : joints["samples"][0]["q"]) current += std::to_string(q.get<double>()) + " ";
  r = run({"ik", path("timed.json"), "--current", current, "-o", path("joints2.json")});
  EXPECT_EQ(r.exit_code, 0) << r.err;

  r = run({"reach", traj});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json reach = nlohmann::json::parse(r.out);
  EXPECT_EQ(reach["format"], "aimpath.reach/1");
  EXPECT_EQ(reach["points"], 30);
  EXPECT_EQ(reach["reachable"], 30);
  EXPECT_TRUE(reach["first_unreachable"].is_null());
  EXPECT_NE(r.err.find("reach: 30 of 30"), std::string::npos);
}

TEST_F(MotionCliTest, ReachReportsTheMissOfPointsOutOfReach) {
  // From 0.5 m ahead of the waist axis out to 2.5 m: the arm (1.1 m) reaches the first part.
  const std::string traj = line_file("far.json", Vec3(0.8, 0, -1.45), Vec3(2.8, 0, -1.45), 21);
  const Outcome r = run({"reach", traj, "-o", path("reach.json"), "--csv", path("reach.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const nlohmann::json reach = nlohmann::json::parse(slurp(path("reach.json")));
  const int reachable = reach["reachable"];
  EXPECT_GT(reachable, 0);
  EXPECT_LT(reachable, 21);
  EXPECT_EQ(reach["first_unreachable"], reachable);
  // The last point is 2.5 m ahead of the waist axis and 0.6 m below the shoulder:
  // |(2.5, 0.6)| − 1.1 ≈ 1.47 m at least.
  EXPECT_GT(reach["max_miss_m"].get<double>(), 1.45);
  EXPECT_FALSE(reach["per_point"][20]["reachable"].get<bool>());
  EXPECT_NE(r.err.find("first unreachable: point"), std::string::npos);
}

TEST_F(MotionCliTest, IkRefusesWhatTheArmCannotDoAndWritesNothing) {
  const std::string far = line_file("far.json", Vec3(2.0, 0, -1.45), Vec3(2.2, 0, -1.45));
  ASSERT_EQ(run({"smooth", far, "--speed", "0.05", "-o", path("far_timed.json")}).exit_code, 0);
  expect_error(run({"ik", path("far_timed.json"), "-o", path("j.json"), "--csv", path("j.csv")}), 5,
               "sample 0 (t = 0.000 s): tool pose not reachable");
  EXPECT_FALSE(fs::exists(path("j.json")));
  EXPECT_FALSE(fs::exists(path("j.csv")));

  const std::string near = line_file("near.json", Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45));
  ASSERT_EQ(run({"smooth", near, "--speed", "1.5", "--accel", "4", "-o", path("fast.json")}).exit_code, 0);
  expect_error(run({"ik", path("fast.json"), "-o", path("j.json")}), 5, "exceeds");
  EXPECT_FALSE(fs::exists(path("j.json")));
  const Outcome slowed = run({"ik", path("fast.json"), "--slow-down", "-o", path("j.json")});
  ASSERT_EQ(slowed.exit_code, 0) << slowed.err;
  EXPECT_NE(slowed.err.find("slow-down: time-optimal under the joint limits, "), std::string::npos) << slowed.err;
  EXPECT_NE(slowed.err.find("\nslow: "), std::string::npos) << slowed.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(path("j.json")));
  EXPECT_LT(j["slow_down_factor"].get<double>(), 1.0);

  expect_error(run({"ik", path("fast.json"), "--current", "0 0 0 0 0", "-o", path("k.json")}), 5,
               "from the current position");
  expect_error(run({"ik", path("fast.json"), "--current", "0 0 0", "-o", path("k.json")}), 2, "--current");
  expect_error(run({"ik", path("fast.json"), "--current", "0 0 x 0 0", "-o", path("k.json")}), 2, "--current");
  expect_error(run({"ik", path("fast.json"), "--mount", "1 2 3", "-o", path("k.json")}), 2, "--mount");
  EXPECT_FALSE(fs::exists(path("k.json")));
}

TEST_F(MotionCliTest, MalformedInputAndArguments) {
  expect_error(run({"smooth", path("missing.json"), "--speed", "0.1", "-o", path("t.json")}), 4, "missing.json");
  spit(path("bad.json"), "{\"format\": \"aimpath.trajectory/1\", ");
  expect_error(run({"smooth", path("bad.json"), "--speed", "0.1", "-o", path("t.json")}), 3, "bad.json");
  const std::string traj = line_file("traj.json", Vec3(0.7, 0, -1.45), Vec3(0.8, 0, -1.45));
  expect_error(run({"smooth", traj, "--speed", "0", "-o", path("t.json")}), 2, "--speed");
  expect_error(run({"smooth", traj, "--speed", "nan", "-o", path("t.json")}), 2, "--speed");
  expect_error(run({"smooth", traj, "-o", path("t.json")}), 2, "--speed");
  expect_error(run({"smooth", traj, "--speed", "0.1", "--tolerance", "-1", "-o", path("t.json")}), 2, "--tolerance");
  EXPECT_FALSE(fs::exists(path("t.json")));

  // A trajectory file given to ik (not a timed one) names the format.
  expect_error(run({"ik", traj, "-o", path("j.json")}), 3, "format");
  ASSERT_EQ(run({"smooth", traj, "--speed", "0.05", "-o", path("timed.json")}).exit_code, 0);
  spit(path("arm.urdf"), "<robot name='broken'><link name='a'/>");
  expect_error(run({"ik", path("timed.json"), "--arm", path("arm.urdf"), "-o", path("j.json")}), 3, "arm.urdf");
  expect_error(run({"ik", path("timed.json"), "--arm", path("nope.urdf"), "-o", path("j.json")}), 4, "nope.urdf");
  expect_error(run({"reach", traj, "--arm", path("arm.urdf")}), 3, "arm.urdf");
  expect_error(run({"reach", path("missing.json")}), 4, "missing.json");
  EXPECT_FALSE(fs::exists(path("j.json")));
  std::vector<std::string> files = listing();
  for (const auto& f : files) EXPECT_EQ(f.find(".tmp"), std::string::npos) << f;

  // A single point: one sample at t = 0.
  const std::string one = line_file("one.json", Vec3(0.7, 0, -1.45), Vec3(0.7, 0, -1.45), 1);
  const Outcome single = run({"smooth", one, "--speed", "0.05", "-o", path("one_timed.json")});
  ASSERT_EQ(single.exit_code, 0) << single.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(path("one_timed.json")))["samples"].size(), 1u);
}

}  // namespace
}  // namespace aimpath
