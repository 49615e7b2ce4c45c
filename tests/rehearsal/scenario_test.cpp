// Scenario documents: the built-ins are the shipped files and read back into the site they
// describe; malformed documents are refused with one line naming the document and field.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/rehearsal/scenario.hpp"
#include "aimpath/rehearsal/site.hpp"
#include "aimpath/scene/scene.hpp"

namespace aimpath::rehearsal {
namespace {

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Scenario, BuiltinsAreTheShippedFilesAndParse) {
  const std::vector<std::string> names = builtin_scenarios();
  ASSERT_EQ(names.size(), 3u);
  EXPECT_EQ(names.front(), "pipeline-cleaning");
  for (const std::string& name : names) {
    EXPECT_EQ(builtin_scenario_text(name), read(std::string(AIMPATH_SCENARIO_DIR) + "/" + name + ".json")) << name;
    const Scenario s = load_scenario(name);
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.operator_script.targets.empty());
  }
  EXPECT_TRUE(builtin_scenario_text("no-such").empty());
}

TEST(Scenario, PipelineCleaningDescribesItsSite) {
  // The pipe rests `embedment` deep in the bottom under its axis point; each rock's centre
  // is radius − embedment above the ground under it.
  const Scenario s = load_scenario("pipeline-cleaning");
  ASSERT_TRUE(s.site.ground.pipe.has_value());
  const scene::Pipe& pipe = *s.site.ground.pipe;
  EXPECT_NEAR(pipe.radius, 0.15, 1e-12);
  const double bottom = scene::bottom_height(s.site.ground, pipe.p_V_axis.x(), pipe.p_V_axis.y());
  EXPECT_NEAR(pipe.p_V_axis.z() - (bottom + pipe.radius), -0.02, 1e-12);
  ASSERT_EQ(s.site.fouling.size(), 1u);
  EXPECT_DOUBLE_EQ(s.site.fouling[0].from, -0.4);
  ASSERT_EQ(s.site.rocks.size(), 2u);
  EXPECT_EQ(s.operator_script.mode, path::PlanMode::kTemplate);
  EXPECT_EQ(s.operator_script.surface, OperatorScript::Surface::kSonar);
  // On top of the pipe's crown the part is fouling, off its stretch plain pipe.
  EXPECT_EQ(part_at(s.site, pipe.p_V_axis.x(), 0.0), SitePart::kFouling);
  EXPECT_EQ(part_at(s.site, pipe.p_V_axis.x(), 0.6), SitePart::kPipe);
  const Rock& rock = s.site.rocks[0];
  EXPECT_EQ(part_at(s.site, rock.centre_W.x(), rock.centre_W.y()), SitePart::kRock);
  EXPECT_NEAR(surface_height(s.site, rock.centre_W.x(), rock.centre_W.y()), rock.centre_W.z() + rock.radius, 1e-12);
}

TEST(Scenario, SedimentSamplingIsFlatOnTheDvl) {
  const Scenario s = load_scenario("sediment-sampling");
  EXPECT_EQ(s.operator_script.surface, OperatorScript::Surface::kDvl);
  EXPECT_EQ(s.operator_script.mode, path::PlanMode::kFlat);
  EXPECT_TRUE(s.site.ground.waves.empty());
  EXPECT_FALSE(s.site.ground.pipe.has_value());
  ASSERT_TRUE(s.site.sampling.has_value());
}

// The message of parse_scenario on text, or "" when it parses.
std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "bad.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string minimal(const std::string& extra_site = "", const std::string& extra = "") {
  return R"({"format": "aimpath.scenario/1", "site": {"bottom": {"depth": 1.5})" + extra_site +
         R"(}, "operator": {"mode": "flat", "targets": [{"pan_deg": 0, "tilt_deg": 70}]})" + extra + "}";
}

TEST(Scenario, MalformedDocumentsNameTheFileAndTheField) {
  EXPECT_EQ(error_of(minimal()), "");
  const std::string wrong_format = error_of(R"({"format": "aimpath.scene/1"})");
  EXPECT_NE(wrong_format.find("bad.json: format: expected \"aimpath.scenario/1\""), std::string::npos) << wrong_format;
  EXPECT_NE(error_of(minimal(R"(, "pipe": {"radius": -0.1})")).find("bad.json: site.pipe.radius: expected a number > 0 and <= 5, found -0.1"),
            std::string::npos);
  EXPECT_NE(error_of(minimal(R"(, "rocks": [{"radus": 0.1}])")).find("bad.json: site.rocks[0].radus: unknown field"),
            std::string::npos);
  EXPECT_NE(error_of(minimal("", R"(, "sonar": {"beams": "many"})")).find("bad.json: sonar.beams: expected a non-negative integer"),
            std::string::npos);
  EXPECT_NE(error_of(minimal("", R"(, "thresholds": {"tool_rms_mm": 0})")).find("bad.json: thresholds.tool_rms_mm"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"format": "aimpath.scenario/1", "site": {}, "operator": {"mode": "flat", "targets": []}})")
                .find("bad.json: operator.targets: expected at least one target"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"format": "aimpath.scenario/1", "site": {}, "operator": {"mode": "template", "targets": [{}]}})")
                .find("bad.json: operator.template"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"format": "aimpath.scenario/1", "site": {}, "operator": {"surface": "dvl", "mode": "transect", "targets": [{}]}})")
                .find("bad.json: operator.mode"),
            std::string::npos);
  EXPECT_NE(error_of("{\"format\": ").find("bad.json: byte"), std::string::npos);
  // Every message is one line.
  for (const std::string& m : {wrong_format, error_of(minimal(R"(, "rocks": [{"radus": 0.1}])"))})
    EXPECT_EQ(m.find('\n'), std::string::npos);
  EXPECT_THROW(load_scenario("/no/such/scenario.json"), IoError);
}

}  // namespace
}  // namespace aimpath::rehearsal
