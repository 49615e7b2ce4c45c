#include "aimpath/path/trajectory_io.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/path/targets_io.hpp"

namespace aimpath::path {
namespace {

using ::testing::HasSubstr;

std::filesystem::path temp_dir() {
  const auto dir = std::filesystem::temp_directory_path() / "aimpath_trajectory_io_test";
  std::filesystem::create_directories(dir);
  return dir;
}

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

template <typename F>
std::string input_error_message(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected InputError";
  return {};
}

// Values with every mantissa bit in use (seeded), so a printed number that is not the
// shortest round-trip form (e.g. only 15 significant digits) would read back different.
TrajectoryDocument random_document(std::uint32_t seed, std::size_t n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  const auto unit = [&] { return Vec3(u(rng), u(rng), u(rng)).normalized(); };
  TrajectoryDocument doc;
  doc.trajectory.mode = Mode::kTransect;
  doc.trajectory.targets = {{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}};
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    TrajectoryPoint pt;
    pt.p = Vec3(u(rng), u(rng), u(rng)) * 1e-3;  // small values: exponents in the text
    pt.a = unit();
    pt.n = unit();
    pt.o = pt.a.cross(pt.n);
    s += std::abs(u(rng));
    pt.s = s;
    pt.segment = static_cast<int>(i / 3);
    if (i % 2 == 0) pt.triangle = static_cast<std::uint32_t>(i * 1000003u);
    pt.bridge = i % 5 == 1;
    doc.trajectory.points.push_back(pt);
  }
  doc.surface.kind = SurfaceRecord::Kind::kMesh;
  doc.surface.file = "scan \"1\".ply";
  doc.surface.vertices = 1234;
  doc.surface.faces = 2345;
  doc.standoff = 0.05 / 3.0;
  doc.orientation = Orientation::kSmooth;
  QualityReport q;
  for (std::size_t i = 0; i < n; ++i) {
    q.distance.push_back(std::abs(u(rng)) * 1e-7);
    q.angle_rad.push_back(std::abs(u(rng)));
  }
  q.max_distance = 1.0 / 3.0;
  q.mean_distance = 1e-300;
  q.max_angle_deg = std::numbers::pi;
  q.mean_angle_deg = 2.0 / 7.0;
  doc.quality = q;
  doc.warnings = {"3 template points skipped", "ünïcode ok"};
  return doc;
}

TEST(TrajectoryJson, RoundTripIsBitExact) {
  const TrajectoryDocument doc = random_document(7, 40);
  const auto path = temp_dir() / "round.json";
  write_trajectory_json(path, doc);
  const TrajectoryDocument back = read_trajectory_json(path);
  EXPECT_EQ(back.trajectory.mode, doc.trajectory.mode);
  ASSERT_EQ(back.trajectory.targets.size(), doc.trajectory.targets.size());
  for (std::size_t i = 0; i < doc.trajectory.targets.size(); ++i) {
    EXPECT_TRUE(same_bits(back.trajectory.targets[i], doc.trajectory.targets[i]));
  }
  ASSERT_EQ(back.trajectory.points.size(), doc.trajectory.points.size());
  for (std::size_t i = 0; i < doc.trajectory.points.size(); ++i) {
    const auto& a = doc.trajectory.points[i];
    const auto& b = back.trajectory.points[i];
    EXPECT_TRUE(same_bits(a.p, b.p)) << i;
    EXPECT_TRUE(same_bits(a.a, b.a)) << i;
    EXPECT_TRUE(same_bits(a.n, b.n)) << i;
    EXPECT_TRUE(same_bits(a.o, b.o)) << i;
    EXPECT_TRUE(same_bits(a.s, b.s)) << i;
    EXPECT_EQ(a.segment, b.segment);
    EXPECT_EQ(a.triangle, b.triangle);
    EXPECT_EQ(a.bridge, b.bridge);
  }
  EXPECT_EQ(back.surface.kind, SurfaceRecord::Kind::kMesh);
  EXPECT_EQ(back.surface.file, doc.surface.file);
  EXPECT_EQ(back.surface.vertices, 1234u);
  EXPECT_EQ(back.surface.faces, 2345u);
  EXPECT_TRUE(same_bits(back.standoff, doc.standoff));
  EXPECT_EQ(back.orientation, Orientation::kSmooth);
  ASSERT_TRUE(back.quality.has_value());
  EXPECT_EQ(back.quality->distance, doc.quality->distance);
  EXPECT_EQ(back.quality->angle_rad, doc.quality->angle_rad);
  EXPECT_TRUE(same_bits(back.quality->mean_distance, 1e-300));
  EXPECT_TRUE(same_bits(back.quality->max_angle_deg, std::numbers::pi));
  EXPECT_EQ(back.warnings, doc.warnings);
  // Writing what was read gives the same text.
  EXPECT_EQ(trajectory_to_json(back), slurp(path));
}

TEST(TrajectoryJson, PlaneSurfaceAndTagsAreWritten) {
  TrajectoryDocument doc;
  doc.trajectory.mode = Mode::kFlat;
  doc.surface.plane.m = Vec3(0, 0, -1);
  doc.surface.plane.d = 2.5;
  const std::string text = trajectory_to_json(doc);
  EXPECT_THAT(text, HasSubstr("\"format\": \"aimpath.trajectory/1\""));
  EXPECT_THAT(text, HasSubstr("\"frame\": \"vehicle\""));
  EXPECT_THAT(text, HasSubstr("\"mode\": \"flat\""));
  EXPECT_THAT(text, HasSubstr("\"kind\": \"plane\""));
  const auto back = parse_trajectory_json(text, "t.json");
  EXPECT_EQ(back.surface.kind, SurfaceRecord::Kind::kPlane);
  EXPECT_EQ(back.surface.plane.m, Vec3(0, 0, -1));
  EXPECT_EQ(back.surface.plane.d, 2.5);
  EXPECT_FALSE(back.quality.has_value());
  EXPECT_TRUE(back.trajectory.points.empty());
}

TEST(TrajectoryJson, NonFiniteValuesAreRefusedAndNothingIsWritten) {
  TrajectoryDocument doc = random_document(3, 4);
  doc.trajectory.points[2].n.y() = std::nan("");
  const auto path = temp_dir() / "nan.json";
  std::filesystem::remove(path);
  try {
    write_trajectory_json(path, doc);
    ADD_FAILURE() << "expected ProcessingError";
  } catch (const ProcessingError& e) {
    EXPECT_THAT(e.what(), HasSubstr("point 3: n"));
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_THROW(trajectory_to_csv(doc.trajectory), ProcessingError);
}

TEST(TrajectoryJson, MalformedFilesNameTheJsonPath) {
  const std::string good = trajectory_to_json(random_document(5, 2));
  struct Case {
    std::string from, to, expected;
  };
  const Case cases[] = {
      {"\"aimpath.trajectory/1\"", "\"aimpath.trajectory/2\"", "t.json: format: expected \"aimpath.trajectory/1\", found 'aimpath.trajectory/2'"},
      {"\"frame\": \"vehicle\"", "\"frame\": \"ned\"", "t.json: frame: expected \"vehicle\", found 'ned'"},
      {"\"frame\": \"vehicle\"", "\"frame_\": \"vehicle\"", "t.json: missing \"frame\""},
      {"\"mode\": \"transect\"", "\"mode\": \"zigzag\"", "t.json: mode: expected flat, transect or template"},
      {"\"kind\": \"mesh\"", "\"kind\": \"nurbs\"", "t.json: surface.kind: expected \"plane\" or \"mesh\""},
      {"\"vertices\": 1234", "\"vertices\": -4", "t.json: surface.vertices: expected a non-negative integer"},
      {"\"segment\": 0", "\"segment\": \"0\"", "t.json: points[0].segment: expected a non-negative integer, found a string"},
      {"\"bridge\": false", "\"bridge\": 0", "t.json: points[0].bridge: expected true or false"},
      {"\"triangle\": null", "\"triangle\": 1.5", "t.json: points[1].triangle: expected a non-negative integer"},
      {"\"orientation\": \"smooth\"", "\"orientation\": \"round\"", "t.json: orientation: expected \"face\", \"smooth\" or \"surface\""},
      {"\"warnings\": [", "\"warnings\": [3,", "t.json: warnings[0]: expected a string, found a number"},
      {"\"points\": [", "\"points\": [7,", "t.json: points[0]: expected an object, found a number"},
      {"\"format\"", "\"fmt\"", "t.json: missing \"format\""},
      {"\"targets\"", "\"targetz\"", "t.json: missing \"targets\""},
      {"{", "[", "t.json: byte"},  // not JSON any more
  };
  for (const Case& c : cases) {
    std::string text = good;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    EXPECT_THAT(input_error_message([&] { parse_trajectory_json(text, "t.json"); }),
                HasSubstr(c.expected))
        << c.to;
  }
}

TEST(TrajectoryJson, BadVectorsAndArcLength) {
  TrajectoryDocument doc = random_document(11, 3);
  const std::string good = trajectory_to_json(doc);
  // Rebuild one point by hand through the JSON text: replace its "a" array.
  const auto replace_first = [&](const std::string& key, const std::string& value) {
    std::string text = good;
    const auto at = text.find("\"" + key + "\": [");
    const auto end = text.find(']', at);
    text.replace(at, end - at + 1, "\"" + key + "\": " + value);
    return text;
  };
  EXPECT_THAT(input_error_message([&] { parse_trajectory_json(replace_first("a", "[1, 2]"), "t.json"); }),
              HasSubstr("t.json: points[0].a: expected 3 numbers, found an array of 2"));
  EXPECT_THAT(input_error_message([&] { parse_trajectory_json(replace_first("a", "[0.5, 0, 0]"), "t.json"); }),
              HasSubstr("t.json: points[0].a: expected a unit vector"));
  EXPECT_THAT(input_error_message([&] { parse_trajectory_json(replace_first("p", "[1, \"x\", 3]"), "t.json"); }),
              HasSubstr("t.json: points[0].p[1]: expected a number, found a string"));
  doc.trajectory.points[2].s = doc.trajectory.points[1].s - 0.1;
  EXPECT_THAT(input_error_message([&] { parse_trajectory_json(trajectory_to_json(doc), "t.json"); }),
              HasSubstr("t.json: points[2].s: arc length decreases"));
  EXPECT_THROW(read_trajectory_json("/nonexistent/traj.json"), IoError);
}

TEST(TrajectoryCsv, HeaderAndOneRowPerPointReadingBackExactly) {
  const TrajectoryDocument doc = random_document(9, 25);
  const auto path = temp_dir() / "traj.csv";
  write_trajectory_csv(path, doc.trajectory);
  std::istringstream in(slurp(path));
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "px,py,pz,ax,ay,az,nx,ny,nz,ox,oy,oz,s,segment,triangle,bridge");
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(rows, doc.trajectory.points.size());
    const auto& pt = doc.trajectory.points[rows];
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    ASSERT_EQ(fields.size(), 16u) << line;
    EXPECT_TRUE(same_bits(std::stod(fields[0]), pt.p.x()));
    EXPECT_TRUE(same_bits(std::stod(fields[5]), pt.a.z()));
    EXPECT_TRUE(same_bits(std::stod(fields[12]), pt.s));
    EXPECT_EQ(std::stoi(fields[13]), pt.segment);
    EXPECT_EQ(std::stoll(fields[14]), pt.triangle ? static_cast<long long>(*pt.triangle) : -1);
    EXPECT_EQ(fields[15], pt.bridge ? "1" : "0");
    ++rows;
  }
  EXPECT_EQ(rows, doc.trajectory.points.size());
}

TEST(TargetsJson, RaysAndCamera) {
  const auto rays = parse_targets_json(
      R"({"format": "aimpath.targets/1", "frame": "vehicle",
          "rays": [{"origin": [0, 0, 0], "direction": [1, 0, -1]},
                   {"origin": [0.5, -1, 0.25], "direction": [0, 0, -2]}]})",
      "targets.json");
  ASSERT_EQ(rays.size(), 2u);
  EXPECT_EQ(rays[1].origin_V, Vec3(0.5, -1, 0.25));
  EXPECT_EQ(rays[1].direction_V, Vec3(0, 0, -2));
  const auto camera = parse_targets_json(
      R"({"camera": {"position": [0.3, 0, -0.2], "pan_tilt_deg": [[0, 90], [90, 0], [0, 30]]}})",
      "targets.json");
  ASSERT_EQ(camera.size(), 3u);
  // direction = (cos t·cos p, cos t·sin p, −sin t): straight down, left, 30° down ahead.
  constexpr double kTrig = 1e-15;  // cos(90°) in double
  EXPECT_LT((camera[0].direction_V - Vec3(0, 0, -1)).norm(), kTrig);
  EXPECT_LT((camera[1].direction_V - Vec3(0, 1, 0)).norm(), kTrig);
  EXPECT_LT((camera[2].direction_V - Vec3(std::sqrt(3.0) / 2, 0, -0.5)).norm(), kTrig);
  EXPECT_EQ(camera[2].origin_V, Vec3(0.3, 0, -0.2));
}

TEST(TargetsJson, MalformedFilesNameTheJsonPath) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {R"({"rays":[{"origin":[0,0,0],"direction":[0,0,-1]},{"origin":[0,0,0],"direction":[1,2]}]})",
       "targets.json: rays[1].direction: expected 3 numbers, found an array of 2"},
      {R"({"rays":[{"origin":[0,0,0]}]})", "targets.json: rays[0]: missing \"direction\""},
      {R"({"rays":[{"origin":[0,"a",0],"direction":[0,0,-1]}]})",
       "targets.json: rays[0].origin[1]: expected a number, found a string"},
      {R"({"rays":[{"origin":[0,0,0],"direction":[0,0,0]}]})",
       "targets.json: rays[0].direction: is zero"},
      {R"({"rays":{}})", "targets.json: rays: expected an array, found an object"},
      {R"({"rays":[]})", "targets.json: rays: no indication given"},
      {R"({"rays":[3]})", "targets.json: rays[0]: expected an object, found a number"},
      {R"({"camera":{"position":[0,0,0],"pan_tilt_deg":[[0,10],[5]]}})",
       "targets.json: camera.pan_tilt_deg[1]: expected 2 numbers, found an array of 1"},
      {R"({"camera":{"pan_tilt_deg":[[0,10]]}})", "targets.json: camera: missing \"position\""},
      {R"({"camera":{"position":[0,0,0]}})", "targets.json: camera: missing \"pan_tilt_deg\""},
      {R"({"camera":{"position":[0,0,0],"pan_tilt_deg":[]}})",
       "targets.json: camera.pan_tilt_deg: no indication given"},
      {R"({"camera":[1,2]})", "targets.json: camera: expected an object"},
      {R"({"points":[]})", "targets.json: expected exactly one of \"rays\" or \"camera\""},
      {R"({"rays":[],"camera":{}})", "targets.json: expected exactly one of"},
      {R"({"frame":"ned","rays":[]})", "targets.json: frame: expected \"vehicle\", found 'ned'"},
      {R"({"format":"aimpath.trajectory/1","rays":[]})", "targets.json: format: expected \"aimpath.targets/1\""},
      {R"([1,2,3])", "targets.json: expected an object, found an array of 3"},
      {R"({"rays":[{"origin":[0,0,0],"direction":[0,0,-1]})", "targets.json: byte"},
      {R"({"rays":[{"origin":[0,0,1e999],"direction":[0,0,-1]}]})", "targets.json: number overflow"},
      {"", "targets.json: byte"},
  };
  for (const Case& c : cases) {
    EXPECT_THAT(input_error_message([&] { parse_targets_json(c.text, "targets.json"); }),
                HasSubstr(c.expected))
        << c.text;
  }
}

TEST(TargetsJson, ReadsAFileAndNamesIt) {
  const auto path = temp_dir() / "targets.json";
  std::ofstream(path) << R"({"rays":[{"origin":[0,0,0],"direction":[0,0,-1]}]})";
  EXPECT_EQ(read_targets_json(path).size(), 1u);
  std::ofstream(path) << R"({"rays":[{"origin":[0,0],"direction":[0,0,-1]}]})";
  EXPECT_THAT(input_error_message([&] { read_targets_json(path); }),
              HasSubstr(path.string() + ": rays[0].origin"));
  EXPECT_THROW(read_targets_json("/nonexistent/targets.json"), IoError);
}

}  // namespace
}  // namespace aimpath::path
