// `aimpath sim` end to end: a malformed scenario fails with one line naming the file and the
// field and writes nothing; bad arguments are usage errors; a short scenario runs through
// the whole loop (sonar, plan, the link to the controller, execution) and passes.
#include <nlohmann/json.hpp>

#include "cli_fixture.hpp"

namespace aimpath::testing_cli {
namespace {

class Sim : public CliFixture {};

// A straight pass of 0.2 m on a flat bottom seen by the sonar (the rehearsal stage's test
// scenario), in a 0.1 m/s current.
constexpr const char* kShort = R"({
  "format": "aimpath.scenario/1", "name": "short-pass", "seed": 3,
  "site": {"bottom": {"depth": 1.5}},
  "current": {"speed": 0.1, "direction_deg": 30},
  "sonar": {"beams": 24, "pings": 24},
  "hover_s": 2,
  "operator": {"mode": "flat", "step": 0.02, "speed": 0.05,
               "targets": [{"pan_deg": 26.57, "tilt_deg": 79.44}, {"pan_deg": -26.57, "tilt_deg": 79.44}]}
})";

TEST_F(Sim, MalformedScenarioFailsClearlyWithNothingWritten) {
  std::string bad = kShort;
  bad.replace(bad.find("\"depth\": 1.5"), 12, "\"depth\": -1.5");
  spit(path("bad.json"), bad);
  expect_error(run({"sim", "--scenario", path("bad.json"), "--out", path("out")}), 3,
               "bad.json: site.bottom.depth: expected a number > 0");
  EXPECT_FALSE(fs::exists(path("out")));
  spit(path("typo.json"), std::string(kShort).replace(std::string(kShort).find("\"hover_s\""), 9, "\"hover\""));
  expect_error(run({"sim", "--scenario", path("typo.json"), "--out", path("out")}), 3, "typo.json: hover: unknown field");
  EXPECT_FALSE(fs::exists(path("out")));
}

TEST_F(Sim, BadArgumentsAreUsageErrorsAndAMissingScenarioAnIoError) {
  expect_error(run({"sim", "--fault", "melt@1", "--out", path("out")}), 2, "--fault melt@1");
  expect_error(run({"sim", "--current", "fast", "--out", path("out")}), 2, "--current fast");
  expect_error(run({"sim", "--scenario", path("none.json"), "--out", path("out")}), 4, "no such scenario file");
  EXPECT_FALSE(fs::exists(path("out")));
}

TEST_F(Sim, AShortScenarioRunsTheWholeLoopAndPasses) {
  spit(path("short.json"), kShort);
  const Outcome r = run({"sim", "--scenario", path("short.json"), "--out", path("out")});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("outcome: done; PASS"), std::string::npos) << r.out;
  // Progress on stderr with the operation stage's words.
  for (const char* step : {"sim: short-pass: hover", "sim: sonar sweep 1/1", "plan: mode: flat", "solve: valid:",
                           "upload: joints (aimpath.joints/1", "controller DONE"})
    EXPECT_NE(r.err.find(step), std::string::npos) << step << " in " << r.err;
  const nlohmann::json m = nlohmann::json::parse(slurp(path("out/metrics.json")));
  EXPECT_EQ(m["pass"], true);
  EXPECT_LE(m["tool"]["position_rms"].get<double>(), 0.010);
  for (const char* f : {"log.csv", "camera.png", "top.png", "side.png", "plot_tool_error.svg", "scan.ply"})
    EXPECT_TRUE(fs::is_regular_file(path(std::string("out/") + f))) << f;
  // The mosaic is what `aimpath mesh` takes.
  const Outcome mesh = run({"mesh", path("out/scan.ply"), "-o", path("mesh.ply")});
  EXPECT_EQ(mesh.exit_code, 0) << mesh.err;
}

// `make demo` runs the default scenario, and each built-in is a rehearsal a user starts
// from: as shipped (their seeds, with collisions checked by default), each runs to its end
// and meets its own thresholds.
TEST_F(Sim, EveryBuiltInScenarioPassesAsShipped) {
  for (const std::string name : {"pipeline-cleaning", "sediment-sampling", "rough-transect"}) {
    const Outcome r = run({"sim", "--scenario", name, "--out", path("out-" + name)});
    EXPECT_EQ(r.exit_code, 0) << name << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("outcome: done; PASS"), std::string::npos) << name << "\n" << r.out;
  }
}

}  // namespace
}  // namespace aimpath::testing_cli
