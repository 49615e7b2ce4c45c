// The pictures against geometry: the camera's projection inverts its pixel rays, the
// ray-cast picture sees the sand straight down and the water above the horizon, the views'
// pixel maps, the PNG's signature, the plot's polylines.
#include <gtest/gtest.h>

#include <cmath>

#include "aimpath/raycast/bvh.hpp"
#include "aimpath/rehearsal/render.hpp"
#include "aimpath/rehearsal/scenario.hpp"
#include "aimpath/rehearsal/site.hpp"

namespace aimpath::rehearsal {
namespace {

TEST(Render, CameraProjectsOntoItsOpticalAxisAndSeesTheBottom) {
  const Scenario s = load_scenario("sediment-sampling");
  const TriangleMesh mesh = site_mesh(s.site, -1.0, 2.0, -1.5, 1.5, 0.05);
  const raycast::Bvh bvh(mesh);
  CameraView c;
  c.p_W = Vec3(0.5, 0.0, -0.3);
  c.forward_W = Vec3(0.0, 0.0, -1.0);
  c.width = 64;
  c.height = 48;
  const auto centre = project(c, c.p_W + 2.0 * c.forward_W);
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(centre->x(), 32.0, 1e-9);
  EXPECT_NEAR(centre->y(), 24.0, 1e-9);
  EXPECT_FALSE(project(c, c.p_W - c.forward_W).has_value());  // behind
  // 60° across 64 pixels: a point 1 m down and tan(30°) m to the side is at the edge.
  const Vec3 edge = c.p_W + Vec3(0.0, 0.0, -1.0) + std::tan(M_PI / 6) * Vec3::UnitX();  // the picture's right when looking down
  EXPECT_NEAR(project(c, edge)->x(), 64.0, 1e-9);
  const Image down = render_camera(bvh, mesh, s.site, c);
  ASSERT_EQ(down.rgb.size(), 64u * 48u * 3u);
  const std::size_t mid = (24u * 64u + 32u) * 3u;
  EXPECT_GT(down.rgb[mid], down.rgb[mid + 2]);  // sand: more red than blue
  c.forward_W = Vec3(1.0, 0.0, 0.0);           // level: the upper half is open water
  const Image level = render_camera(bvh, mesh, s.site, c);
  EXPECT_EQ(level.rgb[0], 12);
  EXPECT_EQ(level.rgb[1], 34);
  EXPECT_EQ(level.rgb[2], 56);
}

TEST(Render, ViewsMapTheRegionAndEncodeAsPng) {
  const Scenario s = load_scenario("pipeline-cleaning");
  ViewRegion r;
  const Image top = render_top(s.site, r, 50.0);
  EXPECT_EQ(top.width, 100);
  EXPECT_EQ(top.height, 100);
  EXPECT_EQ(top_pixel(r, 50.0, Vec3(r.x_min, r.y_max, 0)), Eigen::Vector2d(0, 0));
  EXPECT_LT((side_pixel(r, 50.0, Vec3(r.x_max, 0, r.z_min)) - Eigen::Vector2d(100, 110)).norm(), 1e-9);
  const Image side = render_side(s.site, r, 0.0, 50.0);
  // Straight above the pipe's axis: water above its crown, pipe below it.
  const scene::Pipe& pipe = *s.site.ground.pipe;
  const Eigen::Vector2d above = side_pixel(r, 50.0, pipe.p_V_axis + Vec3(0, 0, pipe.radius + 0.05));
  const Eigen::Vector2d inside = side_pixel(r, 50.0, pipe.p_V_axis);
  const auto px = [&](const Eigen::Vector2d& p) {
    return side.rgb[(static_cast<std::size_t>(p.y()) * static_cast<std::size_t>(side.width) + static_cast<std::size_t>(p.x())) * 3];
  };
  EXPECT_EQ(px(above), 12);
  EXPECT_NE(px(inside), 12);
  const std::vector<std::uint8_t> png = encode_png(top);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  EXPECT_EQ(png[2], 'N');
  EXPECT_EQ(png[3], 'G');
  const std::string svg = svg_plot("t", "mm", {0.0, 1.0, 2.0}, {{"a", {0.0, 1.0, 4.0}, "#000"}});
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  EXPECT_EQ(svg.rfind("</svg>\n"), svg.size() - 7);
}

// A band is shaded over its stretch of time on the plot's time axis: the plot area spans
// x = 70 to 760 - 150 = 610 px for t = 0..10 s, so 2..5 s is x = 178 to 340 px; a band
// beyond the data is clipped to it, one outside it is not drawn; the name is written where
// it fits.
TEST(Render, PlotBandsShadeTheirStretchOfTime) {
  const std::vector<double> t = {0.0, 5.0, 10.0};
  const std::string svg = svg_plot("t", "mm", t, {{"a", {0.0, 1.0, 2.0}, "#000"}},
                                   {{"transit", 2.0, 5.0, "#fde3c4"}, {"path", 8.0, 12.0, "#d9f0d3"},
                                    {"later", 11.0, 12.0, "#eeeeee"}, {"x", 1.0, 1.0, "#eeeeee"}});
  std::vector<std::string> rects;
  for (std::size_t at = svg.find("<rect class=\"phase\""); at != std::string::npos;
       at = svg.find("<rect class=\"phase\"", at + 1))
    rects.push_back(svg.substr(at, svg.find("</rect>", at) - at));
  ASSERT_EQ(rects.size(), 2u);
  EXPECT_NE(rects[0].find("x=\"178\" y=\"34\" width=\"162\""), std::string::npos) << rects[0];
  EXPECT_NE(rects[0].find("fill=\"#fde3c4\""), std::string::npos);
  EXPECT_NE(rects[1].find("x=\"502\" y=\"34\" width=\"108\""), std::string::npos) << rects[1];  // 8..10 s
  EXPECT_NE(svg.find(">transit</text>"), std::string::npos);
  EXPECT_NE(svg.find(">path</text>"), std::string::npos);
  // Behind the curve: every band before the first polyline.
  EXPECT_LT(svg.rfind("<rect class=\"phase\""), svg.find("<polyline"));
}

}  // namespace
}  // namespace aimpath::rehearsal
