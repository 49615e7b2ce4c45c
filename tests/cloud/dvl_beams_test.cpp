#include "aimpath/cloud/dvl_beams.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

const char* kFourBeams = R"({"beams":[
  {"origin":[0.5, 0.3, -0.2], "direction":[0.5, 0.5, -1], "range": 2.5},
  {"origin":[0.5,-0.3, -0.2], "direction":[0.5,-0.5, -1], "range": 2.4},
  {"origin":[-0.5,0.3, -0.2], "direction":[-0.5,0.5, -1], "range": 2.6},
  {"origin":[-0.5,-0.3,-0.2], "direction":[-0.5,-0.5,-1], "range": 2.5}]})";

TEST(DvlJson, ParsesBeamsInOrder) {
  const auto beams = parse_dvl_json(kFourBeams);
  ASSERT_EQ(beams.size(), 4u);
  EXPECT_EQ(beams[1].origin_V, Vec3(0.5, -0.3, -0.2));
  EXPECT_EQ(beams[2].direction_V, Vec3(-0.5, 0.5, -1));
  EXPECT_EQ(beams[3].range, 2.5);
  // Bottom point: origin + range along the unit direction (|d| = sqrt(1.5)).
  const Vec3 expected = Vec3(0.5, 0.3, -0.2) + 2.5 / std::sqrt(1.5) * Vec3(0.5, 0.5, -1);
  EXPECT_NEAR((bottom_point(beams[0]) - expected).norm(), 0.0, 1e-15);
}

// Each malformed document and the message it must give (file, field, what).
struct BadCase {
  const char* text;
  const char* message;
};

class DvlJsonMalformed : public ::testing::TestWithParam<BadCase> {};

TEST_P(DvlJsonMalformed, NamesTheFileAndTheField) {
  try {
    parse_dvl_json(GetParam().text, "dvl.json");
    ADD_FAILURE() << "accepted " << GetParam().text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().message), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
  }
}

constexpr const char* kOk = R"({"origin":[0,0,0],"direction":[0,0,-1],"range":1})";

INSTANTIATE_TEST_SUITE_P(
    Cases, DvlJsonMalformed,
    ::testing::Values(
        BadCase{R"({"beams":[)", "dvl.json: byte "}, BadCase{"", "dvl.json: byte "},
        BadCase{"[1,2]", "dvl.json: expected an object, found an array of 2"},
        BadCase{R"({"beam":[]})", "dvl.json: missing \"beams\""},
        BadCase{R"({"beams":{}})", "dvl.json: beams: expected an array, found an object"},
        BadCase{R"({"beams":[3]})", "dvl.json: beams[0]: expected an object, found a number"},
        BadCase{R"({"beams":[{"direction":[0,0,-1],"range":1}]})", "dvl.json: beams[0]: missing \"origin\""},
        BadCase{R"({"beams":[{"origin":[0,0],"direction":[0,0,-1],"range":1}]})",
                "dvl.json: beams[0].origin: expected 3 numbers, found an array of 2"},
        BadCase{R"({"beams":[{"origin":"up","direction":[0,0,-1],"range":1}]})",
                "dvl.json: beams[0].origin: expected 3 numbers, found a string"},
        BadCase{R"({"beams":[{"origin":[0,"a",0],"direction":[0,0,-1],"range":1}]})",
                "dvl.json: beams[0].origin[1]: expected a number, found a string"},
        BadCase{R"({"beams":[{"origin":[0,0,0],"range":1}]})", "dvl.json: beams[0]: missing \"direction\""},
        BadCase{R"({"beams":[{"origin":[0,0,0],"direction":[0,0,0],"range":1}]})",
                "dvl.json: beams[0].direction: zero vector"},
        BadCase{R"({"beams":[{"origin":[0,0,0],"direction":[0,0,-1],"range":1},
                             {"origin":[0,0,0],"direction":[0,0,-1],"range":1},
                             {"origin":[0,0,0],"direction":[0,0,-1]}]})",
                "dvl.json: beams[2]: missing \"range\""},
        BadCase{R"({"beams":[{"origin":[0,0,0],"direction":[0,0,-1],"range":null}]})",
                "dvl.json: beams[0].range: expected a number, found null"},
        BadCase{R"({"beams":[{"origin":[0,0,0],"direction":[0,0,-1],"range":-2}]})",
                "dvl.json: beams[0].range: -2, expected > 0"},
        BadCase{R"({"beams":[{"origin":[0,0,0],"direction":[0,0,-1],"range":0}]})",
                "dvl.json: beams[0].range: 0, expected > 0"},
        BadCase{R"({"beams":[{"origin":[0,0,0],"direction":[0,0,-1],"range":1e999}]})",
                "dvl.json: number overflow parsing '1e999'"}));

TEST(DvlJson, ValidBeamAfterAMalformedOneStillNamesTheRightIndex) {
  const std::string text = std::string(R"({"beams":[)") + kOk + "," + kOk + R"(,{"origin":[0,0,0],"direction":[0,0,-1],"range":"far"}]})";
  try {
    parse_dvl_json(text, "survey/dvl.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "survey/dvl.json: beams[2].range: expected a number, found a string");
  }
}

TEST(DvlJson, ReadsAFileAndNamesItInErrors) {
  const auto dir = std::filesystem::temp_directory_path() / "aimpath_dvl_json_test";
  std::filesystem::create_directories(dir);
  const auto good = dir / "good.json";
  const auto bad = dir / "bad.json";
  std::ofstream(good) << kFourBeams;
  std::ofstream(bad) << R"({"beams":[{"origin":[0,0,0],"direction":[0,0,-1]}]})";
  EXPECT_EQ(read_dvl_json(good).size(), 4u);
  try {
    read_dvl_json(bad);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), bad.string() + ": beams[0]: missing \"range\"");
  }
  EXPECT_THROW(read_dvl_json(dir / "missing.json"), IoError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aimpath::cloud
