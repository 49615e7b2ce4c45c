// End-to-end tests of `aimpath smooth`, `aimpath ik` and `aimpath reach`: run the built
// binary on trajectories with known geometry (straight passes on a bottom plane in and out
// of the arm's reach) and on malformed input; check exit codes, the one-line error
// contract and that a failure writes nothing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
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

  // By default the hull is checked: on the branch that fits this line best by itself (elbow
  // up), the approach from 5 cm above its start would bring link 2 within 17.6 mm of it; the
  // branch is chosen for the whole motion, so the elbow-down one, clear all the way.
  r = run({"ik", path("timed.json"), "-o", path("joints.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("valid: every sample reachable, joints within position, velocity and acceleration limits, "
                       "clear of the hull"),
            std::string::npos)
      << r.err;
  // The file's phases, with the check off (unsafe, and said so).
  r = run({"ik", path("timed.json"), "--hull", "none", "-o", path("joints.json"), "--csv", path("joints.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("collisions: not checked (unsafe"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("valid: "), std::string::npos);
  const nlohmann::json joints = nlohmann::json::parse(slurp(path("joints.json")));
  EXPECT_EQ(joints["format"], "aimpath.joints/1");
  EXPECT_EQ(joints["task"], "position+approach");
  ASSERT_EQ(joints["joints"].size(), 5u);
  EXPECT_EQ(joints["joints"][0]["name"], "waist");
  // The approach (5 cm along a by default), the path's samples, the retreat, in order;
  // the junction sample at the path's last point is the retreat's first.
  std::map<std::string, std::size_t> phases;
  std::string order;
  EXPECT_LT(joints["max_position_error_m"].get<double>(), 1e-4);
  for (const auto& s : joints["samples"]) {
    EXPECT_EQ(s["q"].size(), 5u);
    EXPECT_EQ(s["qd"].size(), 5u);
    EXPECT_EQ(s["qdd"].size(), 5u);
    const std::string phase = s["phase"];
    if (phases[phase]++ == 0) order += phase + " ";
  }
  EXPECT_EQ(order, "approach path retreat ");
  EXPECT_GE(phases["path"] + 1, samples.size());
  EXPECT_LE(phases["path"], samples.size());
  ASSERT_EQ(joints["phases"].size(), 3u);
  EXPECT_EQ(joints["phases"][1]["phase"], "path");
  EXPECT_EQ(joints["phases"][1]["first_sample"], phases["approach"]);
  EXPECT_NE(r.err.find("approach: 0.050 m along a"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(path("joints.csv")).substr(0, 10), "t,q_waist,");
  // Without the approach: the path's samples alone.
  r = run({"ik", path("timed.json"), "--approach", "0", "-o", path("joints0.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(path("joints0.json")))["samples"].size(), samples.size());
  expect_error(run({"ik", path("timed.json"), "--approach", "-1", "-o", path("k.json")}), 2, "--approach");
  expect_error(run({"ik", path("timed.json"), "--approach-speed", "0.5", "-o", path("k.json")}), 3, "speed");
  // An infinite clearance would refuse every motion for a reason no one meant: a usage error.
  for (const char* bad : {"-0.01", "inf", "nan", "x"}) {
    SCOPED_TRACE(bad);
    expect_error(run({"ik", path("timed.json"), "--clearance", bad, "-o", path("k.json")}), 2, "--clearance");
    expect_error(run({"reach", path("timed.json"), "--place", "--clearance", bad}), 2, "--clearance");
  }
  EXPECT_FALSE(fs::exists(path("k.json")));

  // Starting where the arm is: its current joints are the first sample's.
  std::string current;
  for (const auto& q : joints["samples"][0]["q"]) current += std::to_string(q.get<double>()) + " ";
  r = run({"ik", path("timed.json"), "--current", current, "--hull", "none", "-o", path("joints2.json")});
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
  const Outcome slowed = run({"ik", path("fast.json"), "--slow-down", "--approach", "0", "-o", path("j.json")});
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

// The demo's transect over the pipe is partly beyond the arm from where the vehicle is
// (about half its points); `reach --place --slow-down` says where to hover instead, having
// verified the whole motion from there, and from there, on the moved trajectory as written,
// reach, smooth and ik (time-optimal, with approach and retreat, clear of the hull) pass at
// every point and sample.
TEST_F(MotionCliTest, PlaceFindsAHoverPoseFromWhichTheDemoTransectIsValid) {
  ASSERT_EQ(run({"demo", "--out", path("demo")}).exit_code, 0);
  Outcome r = run({"plan", "--surface", path("demo/mesh.ply"), "--targets", path("demo/targets_transect.json"),
                   "--mode", "transect", "--bridge-gaps", "-o", path("transect.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // At the requested 5 cm/s the wrist cannot follow the transect from any pose the search
  // finds (ik says so too, and asks for --slow-down): refused after verifying the motion.
  r = run({"reach", "--quiet", path("transect.json"), "--place", "-o", path("never_place.json")});
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_NE(r.err.find("no hover pose within the bounds gives a valid whole motion"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(try --slow-down)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("never_place.json")));
  r = run({"reach", path("transect.json"), "--place", "--slow-down", "-o", path("place.json"), "--moved",
           path("moved.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("verified: the whole motion from the moved vehicle is valid: approach, path and retreat "
                       "(0.050 m along a), smoothed and timed at 0.050 m/s (time-optimal under the joint limits)"),
            std::string::npos)
      << r.err;
  const std::size_t n = nlohmann::json::parse(slurp(path("transect.json")))["points"].size();
  ASSERT_GT(n, 50u);
  const nlohmann::json place = nlohmann::json::parse(slurp(path("place.json")));
  const std::size_t here = place["reachable"];  // per_point: from where the vehicle is
  EXPECT_GT(here, 0u);
  EXPECT_LT(here, n);
  EXPECT_NE(r.err.find("reach: " + std::to_string(here) + " of " + std::to_string(n) +
                       " planned points reachable by paper_5dof from here"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("place: move the vehicle by x "), std::string::npos) << r.err;
  ASSERT_TRUE(place.contains("place"));
  EXPECT_TRUE(place["place"]["found"].get<bool>());
  EXPECT_TRUE(place["place"]["motion_verified"].get<bool>());
  EXPECT_GE(place["place"]["verified_candidates"].get<int>(), 1);
  EXPECT_EQ(place["place"]["reachable"], n);
  EXPECT_EQ(place["place"]["move"]["frame"], "vehicle");
  ASSERT_EQ(place["place"]["move"]["xyz"].size(), 3u);
  const double yaw = place["place"]["move"]["yaw_deg"];
  EXPECT_LE(std::abs(yaw), 30.0);
  const nlohmann::json moved = nlohmann::json::parse(slurp(path("moved.json")));
  EXPECT_NE(moved["warnings"].back().get<std::string>().find("as seen from the vehicle moved by"), std::string::npos);

  // The moved trajectory, through the commands as they are.
  r = run({"reach", path("moved.json"), "-o", path("reach_moved.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(path("reach_moved.json")))["reachable"], n);
  ASSERT_EQ(run({"smooth", path("moved.json"), "--speed", "0.05", "-o", path("moved_timed.json")}).exit_code, 0);
  r = run({"ik", path("moved_timed.json"), "--slow-down", "-o", path("moved_joints.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("valid: every sample reachable, joints within position, velocity and acceleration limits, "
                       "clear of the hull"),
            std::string::npos)
      << r.err;
  const nlohmann::json joints = nlohmann::json::parse(slurp(path("moved_joints.json")));
  for (const auto& s : joints["samples"]) ASSERT_LT(s["position_error_m"].get<double>(), 1e-4);

  expect_error(run({"reach", path("transect.json"), "--moved", path("m.json")}), 2, "--moved");
  expect_error(run({"reach", path("transect.json"), "--slow-down"}), 2, "--slow-down");
  expect_error(run({"reach", path("transect.json"), "--place", "--speed", "0"}), 2, "--speed");
  expect_error(run({"reach", path("transect.json"), "--place", "--bounds", "1 2 3"}), 2, "--bounds");
  // Nowhere within 1 cm: refused, nothing written.
  expect_error(run({"reach", "--quiet", path("transect.json"), "--place", "--bounds", "0.01 0.01 0.01 0", "-o",
                    path("never.json"), "--moved", path("never_moved.json")}),
               5, "no hover pose within the bounds");
  EXPECT_FALSE(fs::exists(path("never.json")));
  EXPECT_FALSE(fs::exists(path("never_moved.json")));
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
  for (const char* bad : {"-1", "nan", "inf", "x"})
    expect_error(run({"smooth", traj, "--speed", "0.1", "--jerk", bad, "-o", path("t.json")}), 2, "--jerk");
  EXPECT_FALSE(fs::exists(path("t.json")));
  // --jerk 0: no jerk limit, the same timing as without the option.
  ASSERT_EQ(run({"smooth", traj, "--speed", "0.05", "--jerk", "0", "-o", path("jerk0.json")}).exit_code, 0);
  ASSERT_EQ(run({"smooth", traj, "--speed", "0.05", "-o", path("nojerk.json")}).exit_code, 0);
  EXPECT_EQ(slurp(path("jerk0.json")), slurp(path("nojerk.json")));
  // The joint-limited re-timing has no jerk limit: a jerk-limited file is refused there,
  // naming where, not timed without it.
  ASSERT_EQ(run({"smooth", traj, "--speed", "0.05", "--jerk", "0.5", "-o", path("jerk.json")}).exit_code, 0);
  expect_error(run({"ik", path("jerk.json"), "--slow-down", "--hull", "none", "-o", path("j.json")}), 5,
               "above the jerk limit 0.5 m/s^3");
  EXPECT_FALSE(fs::exists(path("j.json")));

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
