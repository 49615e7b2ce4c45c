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
#include "aimpath/path/trajectory_svg.hpp"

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

// A small well-formedness check: every tag closed in order, attribute values quoted, no
// bare '&' or '<' in text. Returns "" when well formed, else what is wrong.
std::string xml_problem(const std::string& xml) {
  std::vector<std::string> open;
  std::size_t i = 0;
  if (xml.rfind("<?xml", 0) == 0) i = xml.find("?>") + 2;
  bool root_seen = false;
  while (i < xml.size()) {
    if (xml[i] == '<') {
      const auto end = xml.find('>', i);
      if (end == std::string::npos) return "unterminated tag at " + std::to_string(i);
      std::string tag = xml.substr(i + 1, end - i - 1);
      int quotes = 0;
      for (char c : tag) quotes += c == '"';
      if (quotes % 2 != 0) return "unbalanced quotes in <" + tag + ">";
      if (tag.find('<') != std::string::npos) return "'<' inside <" + tag + ">";
      if (tag.front() == '/') {
        const std::string name = tag.substr(1);
        if (open.empty() || open.back() != name) return "</" + name + "> closes nothing open";
        open.pop_back();
      } else if (tag.back() != '/') {
        const std::string name = tag.substr(0, tag.find_first_of(" \n"));
        if (open.empty() && root_seen) return "second root element <" + name + ">";
        root_seen = true;
        open.push_back(name);
      }
      i = end + 1;
    } else {
      if (xml[i] == '&') {
        const auto semi = xml.find(';', i);
        const std::string entity = xml.substr(i, semi - i + 1);
        if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;") {
          return "bare & at " + std::to_string(i);
        }
      }
      if (open.empty() && !std::isspace(static_cast<unsigned char>(xml[i]))) {
        return "text outside the root";
      }
      ++i;
    }
  }
  if (!open.empty()) return "<" + open.back() + "> never closed";
  return root_seen ? "" : "no root element";
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(XmlCheck, CatchesMalformedText) {
  EXPECT_EQ(xml_problem("<svg><g></g></svg>"), "");
  EXPECT_NE(xml_problem("<svg><g></svg>"), "");
  EXPECT_NE(xml_problem("<svg a=\"1></svg>"), "");
  EXPECT_NE(xml_problem("<svg>a & b</svg>"), "");
  EXPECT_NE(xml_problem("<svg/><svg/>"), "");
}

Trajectory sample_trajectory() {
  Trajectory t;
  t.mode = Mode::kTemplate;
  t.targets = {{0.0, 0.0, -1.0}, {1.0, 0.5, -1.2}};
  for (int i = 0; i <= 20; ++i) {
    TrajectoryPoint pt;
    const double f = i / 20.0;
    pt.p = Vec3(f, 0.5 * f + 0.05 * std::sin(12 * f), -1.0 - 0.2 * f);
    pt.a = -Vec3::UnitZ();
    pt.s = f * 1.13;
    pt.bridge = i >= 8 && i <= 11;
    t.points.push_back(pt);
  }
  return t;
}

TEST(TrajectorySvg, PlanePictureIsWellFormedAndShowsThePath) {
  Plane plane;
  plane.m = Vec3(0.0, 0.1, -1.0).normalized();
  plane.d = 1.0;
  SvgOptions options;
  options.title = "plan <test> & check";
  const std::string svg = trajectory_svg(sample_trajectory(), plane, options);
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_THAT(svg, HasSubstr("plan &lt;test&gt; &amp; check"));
  EXPECT_EQ(count(svg, "class=\"path\""), 3u);  // before, along and after the bridge
  EXPECT_EQ(count(svg, "stroke-dasharray"), 1u);
  EXPECT_EQ(count(svg, "class=\"target\""), 2u);
  EXPECT_THAT(svg, HasSubstr(">A1<"));
  EXPECT_THAT(svg, HasSubstr(">A2<"));
  EXPECT_THAT(svg, HasSubstr("x fwd"));
  EXPECT_THAT(svg, HasSubstr("y left"));
  EXPECT_THAT(svg, HasSubstr(" m</text>"));  // scale bar
  EXPECT_THAT(svg, HasSubstr("class=\"profile\""));
  EXPECT_THAT(svg, HasSubstr("class=\"ground\""));
  EXPECT_THAT(svg, HasSubstr("url(#zscale)"));
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  const auto path = temp_dir() / "view.svg";
  write_svg(path, svg);
  EXPECT_EQ(slurp(path), svg);
}

TEST(TrajectorySvg, MeshPictureShadesTrianglesNearThePath) {
  TriangleMesh mesh;
  for (int i = 0; i <= 10; ++i) {
    for (int j = 0; j <= 10; ++j) {
      mesh.vertices.emplace_back(-0.5 + 0.2 * i, -0.5 + 0.2 * j, -1.0 - 0.02 * i);
    }
  }
  for (std::uint32_t i = 0; i < 10; ++i) {
    for (std::uint32_t j = 0; j < 10; ++j) {
      const std::uint32_t a = i * 11 + j;
      mesh.faces.push_back({a, a + 11, a + 12});
      mesh.faces.push_back({a, a + 12, a + 1});
    }
  }
  const MeshSurface surface(mesh);
  const std::string svg = trajectory_svg(sample_trajectory(), surface);
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_GT(count(svg, "<polygon fill=\"#"), 20u);
  EXPECT_THAT(svg, HasSubstr("class=\"ground\""));
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  SvgOptions few;
  few.max_triangles = 10;
  const std::string thin = trajectory_svg(sample_trajectory(), surface, few);
  EXPECT_EQ(xml_problem(thin), "");
  EXPECT_LE(count(thin, "<polygon fill=\"#"), 10u);
  EXPECT_THAT(thin, HasSubstr("triangles in view not drawn"));
}

TEST(TrajectorySvg, EmptyAndSinglePointTrajectoriesStillDraw) {
  Plane plane;
  plane.d = 2.0;
  Trajectory empty;
  const std::string svg = trajectory_svg(empty, plane);
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_THAT(svg, HasSubstr("no trajectory points"));
  Trajectory one;
  one.points.resize(1);
  one.points[0].p = Vec3(1, 2, -2);
  EXPECT_EQ(xml_problem(trajectory_svg(one, plane)), "");
  EXPECT_EQ(trajectory_svg(one, plane).find("nan"), std::string::npos);
}

}  // namespace
}  // namespace aimpath::path
