// The console's script format: actions parsed whole, a bad line named by file and line.
#include "aimpath/gui/script.hpp"

#include <gtest/gtest.h>

#include "aimpath/gui/mesh_lod.hpp"

namespace aimpath::gui {
namespace {

TEST(Script, ParsesActionsCommentsAndQuotes) {
  const Script s = parse_script("# demo\n\nload demo/mesh.ply\ncamera 0.3 0 -0.3\npan_tilt 12.5 60\r\n"
                                "target  # first\ntemplate \"0.06*sin(45 * x)\"\nwait\nwait 0.5\n",
                                "demo.txt");
  ASSERT_EQ(s.actions.size(), 7u);
  EXPECT_EQ(s.actions[0].verb, "load");
  EXPECT_EQ(s.actions[0].args[0], "demo/mesh.ply");
  EXPECT_EQ(s.actions[0].line, 3);
  EXPECT_EQ(s.actions[1].number(2), -0.3);
  EXPECT_EQ(s.actions[2].number(0), 12.5);
  EXPECT_TRUE(s.actions[3].args.empty());
  EXPECT_EQ(s.actions[4].args[0], "0.06*sin(45 * x)");
  EXPECT_TRUE(s.actions[5].args.empty());
  EXPECT_EQ(s.actions[6].number(0), 0.5);

  const Script more = parse_script("mount \"0.3 0 -0.8 180 0 0\"\narm paper\nslow_down on\npoints accuracy\n"
                                   "pose_time 2.5\ntemplate_points pts.csv\nshow_arm off\n",
                                   "more.txt");
  ASSERT_EQ(more.actions.size(), 7u);
  EXPECT_EQ(more.actions[0].args[0], "0.3 0 -0.8 180 0 0");
  EXPECT_EQ(more.actions[4].number(0), 2.5);
  EXPECT_EQ(more.actions[6].args[0], "off");
}

TEST(Script, ABadLineIsNamedByFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      parse_script(text, "s.txt");
    } catch (const ScriptError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("target\nfly away\n").rfind("s.txt:2: unknown action 'fly'", 0), 0u);
  EXPECT_EQ(message("pan_tilt 10\n").rfind("s.txt:1: pan_tilt takes 2 argument(s), found 1", 0), 0u);
  EXPECT_EQ(message("\n\npan abc\n"), "s.txt:3: pan: expected a number, found 'abc'");
  EXPECT_EQ(message("pan nan\n"), "s.txt:1: pan: expected a number, found 'nan'");
  EXPECT_EQ(message("mode sideways\n"), "s.txt:1: mode: expected auto, flat, transect, template, found 'sideways'");
  EXPECT_EQ(message("template \"0.1*x\n"), "s.txt:1: unterminated quote");
  EXPECT_EQ(message("wait -1\n"), "s.txt:1: wait: expected seconds >= 0, found '-1'");
  EXPECT_EQ(message("target extra\n").rfind("s.txt:1: target takes 0 argument(s), found 1", 0), 0u);
  EXPECT_EQ(message("points colour\n"), "s.txt:1: points: expected reach, accuracy, found 'colour'");
  EXPECT_EQ(message("slow_down yes\n"), "s.txt:1: slow_down: expected on, off, found 'yes'");
  EXPECT_EQ(message("pose_time soon\n"), "s.txt:1: pose_time: expected a number, found 'soon'");
  // The unknown-action message lists every verb there is.
  const std::string unknown = message("fly\n");
  for (const std::string verb : {"load", "template_points", "slow_down", "arm", "mount", "show_arm", "pose_time",
                                 "points", "screenshot"}) {
    std::string listed = " ", last = " ";
    listed.append(verb).push_back(',');
    last.append(verb).push_back(')');
    EXPECT_TRUE(unknown.find(listed) != std::string::npos || unknown.find(last) != std::string::npos)
        << verb << ": " << unknown;
  }
  EXPECT_THROW(read_script("/nonexistent/script.txt"), ScriptError);
  EXPECT_THROW(read_script("/nonexistent/script.txt"), InputError);  // the command's exit 3
}

TEST(MeshLod, ALargeMeshIsClusteredBelowTheBudgetAndKeepsItsExtent) {
  TriangleMesh mesh;
  const int n = 201;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) mesh.vertices.emplace_back(0.01 * i, 0.01 * j, 0.1 * std::sin(0.05 * i));
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const std::uint32_t a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      mesh.faces.push_back({a, b, d});
      mesh.faces.push_back({a, d, c});
    }
  EXPECT_EQ(display_lod(mesh, mesh.num_faces()).num_faces(), mesh.num_faces());  // fits: as it is
  const TriangleMesh lod = display_lod(mesh, 10000);
  EXPECT_LE(lod.num_faces(), 10000u);
  EXPECT_GT(lod.num_faces(), 2000u);
  Eigen::AlignedBox3d box;
  for (const Vec3& v : lod.vertices) box.extend(v);
  EXPECT_NEAR(box.min().x(), 0.0, 0.05);
  EXPECT_NEAR(box.max().x(), 2.0, 0.05);
  for (const Face& f : lod.faces)
    for (std::uint32_t v : f) ASSERT_LT(v, lod.num_vertices());
}

}  // namespace
}  // namespace aimpath::gui
