// The trajectory pictures, checked structurally: what the legend names, how many
// approach arrows there are, where the profile puts its points, what colour the height
// raster has where, and that labels keep clear of each other.
#include "aimpath/path/trajectory_svg.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include "aimpath/core/error.hpp"

namespace aimpath::path {
namespace {

using ::testing::HasSubstr;

std::filesystem::path temp_dir() {
  const auto dir = std::filesystem::temp_directory_path() / "aimpath_trajectory_svg_test";
  std::filesystem::create_directories(dir);
  return dir;
}

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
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
  EXPECT_EQ(count(svg, "class=\"path"), 3u);  // before, along and after the bridge
  EXPECT_EQ(count(svg, "class=\"path bridge\""), 1u);
  EXPECT_EQ(count(svg, "class=\"profile bridge\""), 1u);
  EXPECT_EQ(count(svg, "class=\"target\""), 2u);
  EXPECT_THAT(svg, HasSubstr(">A1<"));
  EXPECT_THAT(svg, HasSubstr(">A2<"));
  EXPECT_THAT(svg, HasSubstr("x fwd"));
  EXPECT_THAT(svg, HasSubstr("y left"));
  EXPECT_THAT(svg, HasSubstr(" m</text>"));  // scale bar
  EXPECT_THAT(svg, HasSubstr("class=\"profile\""));
  EXPECT_THAT(svg, HasSubstr("id=\"height-raster\""));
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
  const std::string dense = trajectory_svg(sample_trajectory(), surface, few);
  EXPECT_EQ(xml_problem(dense), "");
  EXPECT_EQ(count(dense, "<polygon fill=\"#"), 0u);  // a raster instead
  EXPECT_EQ(count(dense, "id=\"height-raster\""), 1u);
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


// ---- A few element readers for the checks below ----

struct Element {
  std::map<std::string, std::string> attr;
  std::string text;  // for <text>: its content
};

// Every <name ...> element, with its attributes (and for text, what it says).
std::vector<Element> elements(const std::string& svg, const std::string& name) {
  std::vector<Element> out;
  for (auto at = svg.find("<" + name + " "); at != std::string::npos; at = svg.find("<" + name + " ", at + 1)) {
    const auto end = svg.find('>', at);
    const std::string tag = svg.substr(at, end - at);
    Element e;
    // name="value" pairs, scanned by hand: std::regex recurses once per character of a value
    // and overflows the stack on an embedded PNG's base64.
    for (auto eq = tag.find("=\""); eq != std::string::npos; eq = tag.find("=\"", eq + 1)) {
      auto key_at = eq;
      while (key_at > 0 && (std::isalnum(static_cast<unsigned char>(tag[key_at - 1])) || tag[key_at - 1] == ':' ||
                            tag[key_at - 1] == '-'))
        --key_at;
      const auto close = tag.find('"', eq + 2);
      if (close == std::string::npos) break;
      e.attr[tag.substr(key_at, eq - key_at)] = tag.substr(eq + 2, close - eq - 2);
      eq = close;
    }
    if (name == "text") e.text = svg.substr(end + 1, svg.find('<', end) - end - 1);
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<double> numbers(const std::string& text) {
  std::vector<double> v;
  std::string cleaned = text;
  for (char& c : cleaned) if (c == ',') c = ' ';
  std::istringstream in(cleaned);
  for (double x; in >> x;) v.push_back(x);
  return v;
}

bool has_id(const std::string& svg, const std::string& id) { return svg.find("id=\"" + id + "\"") != std::string::npos; }

Trajectory straight(int n, bool bridge_in_the_middle) {
  Trajectory t;
  t.mode = Mode::kTransect;
  t.targets = {{0.0, 0.0, -1.0}, {1.0, 0.0, -1.0}};
  for (int i = 0; i < n; ++i) {
    TrajectoryPoint pt;
    pt.p = Vec3(static_cast<double>(i) / (n - 1), 0.0, -1.0);
    pt.a = -Vec3::UnitZ();
    pt.bridge = bridge_in_the_middle && i >= n / 3 && i <= n / 2;
    t.points.push_back(pt);
  }
  complete_frames(t);
  return t;
}

Plane bottom_at(double depth) {
  Plane plane;
  plane.m = -Vec3::UnitZ();
  plane.d = depth;
  return plane;
}

TEST(TrajectorySvg, LegendNamesWhatIsDrawn) {
  const std::string plain = trajectory_svg(straight(21, false), bottom_at(1.0));
  EXPECT_EQ(xml_problem(plain), "");
  for (const char* id : {"legend", "legend-path", "legend-target", "legend-approach", "legend-ground"})
    EXPECT_TRUE(has_id(plain, id)) << id;
  EXPECT_FALSE(has_id(plain, "legend-bridge"));      // none drawn
  EXPECT_FALSE(has_id(plain, "legend-reachable"));   // no arm given
  EXPECT_FALSE(has_id(plain, "legend-no-surface"));  // a plane is everywhere

  const std::string bridged = trajectory_svg(straight(21, true), bottom_at(1.0));
  EXPECT_TRUE(has_id(bridged, "legend-bridge"));
  EXPECT_THAT(bridged, HasSubstr("class=\"path bridge\""));

  // With an arm: reach colours named with their count, the path drawn in the two styles.
  SvgOptions options;
  options.reach = SvgReach{"paper_5dof", std::vector<bool>(21, true)};
  for (int i = 14; i < 21; ++i) options.reach->reachable[i] = false;
  const std::string reach = trajectory_svg(straight(21, false), bottom_at(1.0), options);
  EXPECT_EQ(xml_problem(reach), "");
  EXPECT_TRUE(has_id(reach, "legend-reachable"));
  EXPECT_TRUE(has_id(reach, "legend-unreachable"));
  EXPECT_FALSE(has_id(reach, "legend-path"));
  EXPECT_THAT(reach, HasSubstr("reachable by paper_5dof (14 of 21 points)"));
  // Points 0..13 in one reachable run, 13..20 (the interval 13-14 included) unreachable.
  const auto lines = elements(reach, "polyline");
  std::size_t reachable_points = 0, unreachable_points = 0;
  for (const Element& e : lines) {
    if (e.attr.at("class") == "path reachable") reachable_points += numbers(e.attr.at("points")).size() / 2;
    if (e.attr.at("class") == "path unreachable") unreachable_points += numbers(e.attr.at("points")).size() / 2;
  }
  EXPECT_EQ(reachable_points, 14u);
  EXPECT_EQ(unreachable_points, 8u);
  options.reach->reachable.pop_back();
  EXPECT_THROW(trajectory_svg(straight(21, false), bottom_at(1.0), options), InputError);
}

TEST(TrajectorySvg, ApproachArrowsAtTheInterval) {
  const Trajectory t = straight(21, false);
  for (std::size_t every : {1u, 5u, 7u, 20u, 50u}) {
    SvgOptions options;
    options.approach_every = every;
    const std::string svg = trajectory_svg(t, bottom_at(1.0), options);
    const auto arrows = elements(svg, "line");
    std::size_t n = 0;
    for (const Element& e : arrows) {
      if (e.attr.count("class") == 0 || e.attr.at("class") != "approach") continue;
      ++n;
      // a = −z on a level bottom: straight down in the profile, the head on the path.
      EXPECT_NEAR(std::stod(e.attr.at("x1")), std::stod(e.attr.at("x2")), 0.011);
      EXPECT_GT(std::stod(e.attr.at("y2")), std::stod(e.attr.at("y1")) + 10);
    }
    EXPECT_EQ(n, (21 + every - 1) / every) << "every " << every;
  }
  // Automatic: about one per 40 px of the profile, so fewer arrows than points here.
  const std::string automatic = trajectory_svg(straight(201, false), bottom_at(1.0));
  const std::size_t n = count(automatic, "class=\"approach\"");
  EXPECT_GE(n, 10u);
  EXPECT_LE(n, 30u);
}

// A transect across a step: level at z = −1 up to x = 0.5, a vertical wall there up to
// z = −0.8, level again beyond. In the vertical plane the profile's x is the horizontal
// distance h = x (the path runs along +x from x = 0): the wall's points share one x.
TEST(TrajectorySvg, ProfileIsDrawnAgainstHorizontalDistance) {
  Trajectory t;
  t.mode = Mode::kTransect;
  std::vector<double> h_expected;
  const auto add = [&](double x, double z, const Vec3& a) {
    TrajectoryPoint pt;
    pt.p = Vec3(x, 0.0, z);
    pt.a = a;
    t.points.push_back(pt);
    h_expected.push_back(x);
  };
  for (int i = 0; i <= 10; ++i) add(0.05 * i, -1.0, -Vec3::UnitZ());
  for (int k = 1; k <= 4; ++k) add(0.5, -1.0 + 0.05 * k, Vec3::UnitX());  // the wall, tool facing +x
  for (int i = 1; i <= 10; ++i) add(0.5 + 0.05 * i, -0.8, -Vec3::UnitZ());
  t.targets = {t.points.front().p, t.points.back().p};
  complete_frames(t);
  const std::string svg = trajectory_svg(t);  // the path alone: no surface needed
  EXPECT_EQ(xml_problem(svg), "");
  std::vector<double> xs, ys;
  for (const Element& e : elements(svg, "polyline")) {
    if (e.attr.at("class").rfind("profile", 0) != 0) continue;
    const auto v = numbers(e.attr.at("points"));
    for (std::size_t i = xs.empty() ? 0 : 2; i + 1 < v.size(); i += 2) xs.push_back(v[i]), ys.push_back(v[i + 1]);
  }
  ASSERT_EQ(xs.size(), t.points.size());
  const double px_per_m = (xs.back() - xs.front()) / (h_expected.back() - h_expected.front());
  for (std::size_t i = 0; i < xs.size(); ++i) {
    EXPECT_NEAR(xs[i], xs.front() + h_expected[i] * px_per_m, 0.011) << "point " << i;
    if (i > 0) {
      EXPECT_GE(xs[i], xs[i - 1]) << "point " << i;
    }
  }
  // One scale for h and z (no exaggeration needed for a 0.2 m wall over 1 m): the wall is
  // 0.2 m tall in the picture too, and it goes up.
  EXPECT_NEAR(ys[10] - ys[14], 0.2 * px_per_m, 0.03);
  // The targets in the profile, at their h.
  const auto targets = elements(svg, "g");
  std::vector<double> target_h;
  for (const Element& e : targets)
    if (e.attr.count("class") && e.attr.at("class") == "target-profile") target_h.push_back(std::stod(e.attr.at("data-h-m")));
  ASSERT_EQ(target_h.size(), 2u);
  EXPECT_NEAR(target_h[0], 0.0, 1e-12);
  EXPECT_NEAR(target_h[1], 1.0, 1e-12);
  // On the wall the approach arrow is horizontal (a = +x, along the travel direction).
  SvgOptions every;
  every.approach_every = 1;
  const auto lines = elements(trajectory_svg(t, every), "line");
  std::vector<Element> arrows;
  for (const Element& e : lines)
    if (e.attr.count("class") && e.attr.at("class") == "approach") arrows.push_back(e);
  ASSERT_EQ(arrows.size(), t.points.size());
  const Element& wall = arrows[12];
  EXPECT_NEAR(std::stod(wall.attr.at("y1")), std::stod(wall.attr.at("y2")), 0.011);
  EXPECT_GT(std::stod(wall.attr.at("x2")), std::stod(wall.attr.at("x1")) + 10);
}

int hex(const std::string& s, int at) { return std::stoi(s.substr(at, 2), nullptr, 16); }

std::vector<unsigned char> unbase64(const std::string& text) {
  const std::string digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<unsigned char> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    acc = acc << 6 | static_cast<std::uint32_t>(digits.find(c));
    bits += 6;
    if (bits >= 8) bits -= 8, out.push_back(static_cast<unsigned char>(acc >> bits & 0xff));
  }
  return out;
}

// A dense mesh (over max_triangles in view) is drawn as a raster; each cell's colour, read
// back through the colour bar's own gradient, is the height a vertical ray finds there.
TEST(TrajectorySvg, HeightRasterShowsTheMeshHeight) {
  TriangleMesh mesh;
  constexpr int kN = 90;
  const auto z_of = [](double x, double y) { return -1.0 + 0.08 * std::sin(4.0 * x) + 0.05 * y; };
  for (int i = 0; i <= kN; ++i)
    for (int j = 0; j <= kN; ++j) {
      const double x = -0.5 + 2.0 * i / kN, y = -0.5 + 1.5 * j / kN;
      mesh.vertices.emplace_back(x, y, z_of(x, y));
    }
  for (std::uint32_t i = 0; i < kN; ++i)
    for (std::uint32_t j = 0; j < kN; ++j) {
      const std::uint32_t a = i * (kN + 1) + j;
      mesh.faces.push_back({a, a + kN + 1, a + kN + 2});
      mesh.faces.push_back({a, a + kN + 2, a + 1});
    }
  const MeshSurface surface(mesh);
  Trajectory t = straight(41, false);
  for (auto& pt : t.points) pt.p.z() = z_of(pt.p.x(), pt.p.y());
  const std::string svg = trajectory_svg(t, surface);
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_EQ(count(svg, "<polygon fill=\"#"), 0u);
  // Small: as polygons (about 100 bytes each) the 16,200 triangles would take 1.6 MB.
  EXPECT_LT(svg.size(), 120000u);

  const auto images = elements(svg, "image");
  ASSERT_EQ(images.size(), 1u);
  const auto extent = numbers(images[0].attr.at("data-extent-m"));
  ASSERT_EQ(extent.size(), 4u);
  const std::string href = images[0].attr.at("xlink:href");
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(href.rfind(prefix, 0), 0u);
  const auto png = unbase64(href.substr(prefix.size()));
  int cols = 0, rows = 0, channels = 0;
  unsigned char* pixels = stbi_load_from_memory(png.data(), static_cast<int>(png.size()), &cols, &rows, &channels, 4);
  ASSERT_NE(pixels, nullptr);
  // The colour bar: its z range and its gradient's stops, interpolated as a viewer does.
  std::vector<double> range;
  for (const Element& g : elements(svg, "g"))
    if (g.attr.count("id") && g.attr.at("id") == "colour-bar") range = numbers(g.attr.at("data-z-range-m"));
  ASSERT_EQ(range.size(), 2u);
  std::vector<std::array<int, 3>> stops;
  for (const Element& s : elements(svg, "stop")) {
    const std::string c = s.attr.at("stop-color");
    stops.push_back({hex(c, 1), hex(c, 3), hex(c, 5)});
  }
  ASSERT_EQ(stops.size(), 5u);
  const auto height_of_colour = [&](const unsigned char* px) {
    double best = 1e9, best_t = 0.0;
    for (int k = 0; k <= 4000; ++k) {
      const double t = k / 4000.0, u = t * 4.0;
      const int i = std::min(3, static_cast<int>(u));
      double d = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double v = stops[i][c] + (u - i) * (stops[i + 1][c] - stops[i][c]);
        d += (v - px[c]) * (v - px[c]);
      }
      if (d < best) best = d, best_t = t;
    }
    return range[0] + best_t * (range[1] - range[0]);
  };
  // Cells across the view: the mesh covers x in [-0.5, 1.5], y in [-0.5, 1.0].
  int checked = 0;
  for (int r = 0; r < rows; r += rows / 7 + 1) {
    for (int c = 0; c < cols; c += cols / 9 + 1) {
      const double x = extent[0] + (c + 0.5) / cols * (extent[2] - extent[0]);
      const double y = extent[3] - (r + 0.5) / rows * (extent[3] - extent[1]);
      const unsigned char* px = pixels + (static_cast<std::size_t>(r) * cols + c) * 4;
      const auto hit = topmost_hit(surface, x, y);
      if (!hit) {
        EXPECT_EQ(px[3], 0) << "no surface at " << x << ", " << y << ": transparent";
        continue;
      }
      ASSERT_EQ(px[3], 255);
      // 8-bit colour between five stops: about 1/300 of the range.
      EXPECT_NEAR(height_of_colour(px), hit->point.z(), 0.01 * (range[1] - range[0])) << x << ", " << y;
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
  stbi_image_free(pixels);
}

// Six targets within a few millimetres: each label finds its own place.
TEST(TrajectorySvg, LabelsDoNotOverlap) {
  Trajectory t = straight(21, false);
  t.targets.clear();
  for (int i = 0; i < 6; ++i) t.targets.emplace_back(0.5 + 0.002 * i, 0.001 * (i % 2), -1.0);
  t.targets.emplace_back(1.0, 0.0, -1.0);
  const std::string svg = trajectory_svg(t, bottom_at(1.0));
  struct Box { double x0, y0, x1, y1; std::string what; };
  std::vector<Box> boxes;
  for (const Element& e : elements(svg, "text")) {
    if (e.attr.count("class") == 0 || e.attr.at("class") != "label") continue;
    // The placer's rule: 0.62 em per character, 1.05 em tall, the baseline 0.8 em down.
    const double x = std::stod(e.attr.at("x")), y = std::stod(e.attr.at("y"));
    boxes.push_back({x, y - 0.8 * 12, x + 0.62 * 12 * e.text.size(), y + 0.25 * 12, e.text});
  }
  ASSERT_EQ(boxes.size(), 14u);  // 7 in the top view, 7 in the profile
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      const Box& a = boxes[i];
      const Box& b = boxes[j];
      EXPECT_FALSE(a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1)
          << a.what << " and " << b.what << " overlap";
    }
  }
  // Nor do they cover a target's marker.
  for (const Element& c : elements(svg, "circle")) {
    if (c.attr.at("r") != "6" && c.attr.at("r") != "5") continue;
    const double cx = std::stod(c.attr.at("cx")), cy = std::stod(c.attr.at("cy")), r = std::stod(c.attr.at("r"));
    for (const Box& b : boxes)
      EXPECT_FALSE(b.x0 < cx + r && cx - r < b.x1 && b.y0 < cy + r && cy - r < b.y1) << b.what << " covers a marker";
  }
}

TEST(TrajectorySvg, PathAloneHasNoSurface) {
  const std::string svg = trajectory_svg(straight(11, true));
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_FALSE(has_id(svg, "height-raster"));
  EXPECT_FALSE(has_id(svg, "colour-bar"));
  EXPECT_FALSE(has_id(svg, "legend-ground"));
  EXPECT_EQ(count(svg, "class=\"ground\""), 0u);
  EXPECT_THAT(svg, HasSubstr("class=\"profile\""));
}

}  // namespace
}  // namespace aimpath::path
