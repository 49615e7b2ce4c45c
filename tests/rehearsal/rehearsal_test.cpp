// Whole rehearsals on a short scenario (a straight pass of 0.2 m on a flat bottom seen by
// the sonar, 3 s of hover): the tool held on its world-fixed path in a 0.2 m/s current,
// better than without compensation; a link loss ending in the controller's watchdog hold
// with the arm stopped; a failed thruster re-allocated around; the files of a run.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "aimpath/core/error.hpp"
#include "aimpath/rehearsal/rehearsal.hpp"

namespace aimpath::rehearsal {
namespace {

// Aimed from the camera at (0.3, 0, −0.3) at (0.5, ±0.1) on the bottom 1.5 m down: pan
// ±26.57°, tilt atan2(1.2, 0.2236) = 79.44°.
constexpr const char* kShortScenario = R"({
  "format": "aimpath.scenario/1",
  "name": "short-pass",
  "seed": 3,
  "site": {"bottom": {"depth": 1.5, "slope": [0.01, 0.0]}},
  "current": {"speed": 0.2, "direction_deg": 30, "gust_rms": 0.02},
  "sonar": {"beams": 24, "pings": 24, "range_noise": 0.003},
  "hover_s": 3,
  "operator": {"surface": "sonar", "mode": "flat", "step": 0.02, "speed": 0.05,
               "targets": [{"pan_deg": 26.57, "tilt_deg": 79.44}, {"pan_deg": -26.57, "tilt_deg": 79.44}]},
  "thresholds": {"tool_rms_mm": 10, "tool_max_mm": 25, "drift_max_mm": 80}
})";

RehearsalOptions short_run(bool compensation) {
  RehearsalOptions o;
  o.scenario = parse_scenario(kShortScenario, "short-pass.json");
  o.compensation = compensation;
  return o;
}

TEST(Rehearsal, CompensationHoldsTheToolWithin10mmInA02Current) {
  // The vehicle is still taking up the current's drag while the arm works (3 s of hover):
  // without compensation the tool moves with it; with it the tool stays on the path fixed
  // in the world, 10 mm RMS at most (the goal), and closer than without.
  const RehearsalResult on = run_rehearsal(short_run(true));
  const RehearsalResult off = run_rehearsal(short_run(false));
  ASSERT_EQ(on.metrics.outcome, "done") << on.metrics.message;
  ASSERT_EQ(off.metrics.outcome, "done") << off.metrics.message;
  EXPECT_GT(on.metrics.samples, 300u);  // 4 s of path at 100 Hz
  EXPECT_LE(on.metrics.tool_rms, 0.010);
  EXPECT_LT(on.metrics.tool_rms, off.metrics.tool_rms);
  EXPECT_GT(off.metrics.drift_max, 0.003);  // there was drift to compensate
  EXPECT_TRUE(on.metrics.pass);
  // The kinematic figure without compensation (the same joints on the moving vehicle) is
  // the compensated run's counterfactual: larger than what compensation achieved, and close
  // to what the run without it measured (which adds the servo's own lag).
  EXPECT_GT(on.metrics.tool_rms_plain, on.metrics.tool_rms);
  EXPECT_NEAR(off.metrics.tool_rms_plain, off.metrics.tool_rms, 0.5 * off.metrics.tool_rms);
  RecordProperty("tool_rms_mm_on_off", std::to_string(on.metrics.tool_rms * 1e3) + " " +
                                           std::to_string(off.metrics.tool_rms * 1e3));
  // The sonar's returns against the site.
  EXPECT_GE(on.metrics.sonar_within_3sigma, 0.99);
  // Every 10 ms logged, from the start to the end of the run.
  ASSERT_FALSE(on.log.empty());
  EXPECT_NEAR(on.log.back().t, on.metrics.simulated_s, 0.011);
  EXPECT_NEAR(static_cast<double>(on.log.size()), on.metrics.simulated_s * 100.0, 2.0);
}

TEST(Rehearsal, LinkLossEndsInTheWatchdogsHoldWithTheArmStopped) {
  // 1 s into the path the surface link goes: heartbeats stop, the controller's watchdog
  // (50 ms) holds, no setpoint follows, the servo holds the last reference and the arm
  // comes to rest. The log runs on to the end.
  RehearsalOptions o = short_run(true);
  o.faults.push_back(parse_fault("link-loss@1.0"));
  const RehearsalResult r = run_rehearsal(o);
  EXPECT_EQ(r.metrics.outcome, "hold");
  ASSERT_TRUE(r.metrics.hold_at.has_value());
  const double lost = r.metrics.execute_start + 1.0;
  EXPECT_GT(*r.metrics.hold_at, lost);
  EXPECT_LE(*r.metrics.hold_at - lost, 0.050 + 0.004);  // the watchdog, plus two steps
  EXPECT_LT(r.metrics.arm_speed_end, 1e-3);
  EXPECT_FALSE(r.metrics.pass);
  // After the hold the reference no longer moves.
  const LogRow* first = nullptr;
  for (const LogRow& row : r.log)
    if (row.t > *r.metrics.hold_at + 0.01) {
      if (!first) first = &row;
      EXPECT_LT((row.q_cmd - first->q_cmd).norm(), 1e-12);
    }
  EXPECT_GT(r.log.back().t, *r.metrics.hold_at + 0.9);
  bool reported = false;
  for (const Event& e : r.events) reported = reported || e.what.find("watchdog") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(Rehearsal, FailedThrusterIsAllocatedAround) {
  RehearsalOptions o = short_run(true);
  o.faults.push_back(parse_fault("thruster-fail:0@0.5"));
  const RehearsalResult r = run_rehearsal(o);
  EXPECT_EQ(r.metrics.outcome, "done") << r.metrics.message;
  EXPECT_LE(r.metrics.tool_rms, 0.010);
  bool reported = false;
  for (const Event& e : r.events) reported = reported || e.what.find("allocation is redone over the other 7") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(Rehearsal, NavigationJumpIsCaughtAndTheOperationHeld) {
  // The navigation's position jumps 0.2 m 1 s into the path: faster than the vehicle can
  // move, so the monitor sends STOP within that step and the controller holds.
  RehearsalOptions o = short_run(true);
  o.faults.push_back(parse_fault("nav-jump@1"));
  const RehearsalResult r = run_rehearsal(o);
  EXPECT_EQ(r.metrics.outcome, "hold");
  ASSERT_TRUE(r.metrics.hold_at.has_value());
  EXPECT_LE(*r.metrics.hold_at - (r.metrics.execute_start + 1.0), 0.005);
  bool caught = false;
  for (const Event& e : r.events) caught = caught || e.what.find("the navigation jumped") != std::string::npos;
  EXPECT_TRUE(caught);
}

TEST(Rehearsal, FaultsAreParsedOrRefused) {
  EXPECT_EQ(parse_fault("nav-jump@2.5").kind, Fault::Kind::kNavJump);
  EXPECT_DOUBLE_EQ(parse_fault("nav-jump@2.5").t, 2.5);
  EXPECT_EQ(parse_fault("thruster-fail:7@0").thruster, 7u);
  EXPECT_EQ(parse_fault("sonar-dropout").kind, Fault::Kind::kSonarDropout);
  EXPECT_EQ(to_string(parse_fault("link-loss@3")), "link-loss@3");
  for (const char* bad : {"link-loss", "link-loss@-1", "link-loss@x", "thruster-fail:8@1", "thruster-fail:@1", "melt@1"})
    EXPECT_THROW(parse_fault(bad), InputError) << bad;
}

TEST(Rehearsal, WritesItsFiles) {
  RehearsalOptions o = short_run(true);
  o.scenario.current.speed = 0.0;
  const RehearsalResult r = run_rehearsal(o);
  const auto dir = std::filesystem::temp_directory_path() / ("aimpath_rehearsal_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  write_rehearsal(r, dir);
  for (const char* f : {"metrics.json", "log.csv", "plot_tool_error.svg", "plot_vehicle.svg", "plot_thrust.svg",
                        "plot_torque.svg", "camera.png", "top.png", "side.png", "scan.ply", "joints.json"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / f)) << f;
  std::ifstream in(dir / "metrics.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  EXPECT_EQ(m["format"], "aimpath.sim_metrics/1");
  EXPECT_EQ(m["outcome"], "done");
  EXPECT_EQ(m["pass"], true);
  std::ifstream png(dir / "camera.png", std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  std::ifstream csv(dir / "log.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,phase,x,y,z,roll,pitch,yaw,q_", 0), 0u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aimpath::rehearsal
