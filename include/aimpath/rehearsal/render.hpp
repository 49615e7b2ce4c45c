// A rehearsal's pictures, without a GPU: the pan/tilt camera's view rendered by casting
// one ray per pixel through the site's mesh with the project's BVH (raycast::Bvh), top
// and side views of the site, paths drawn over them, PNG encoding (stb_image_write), and
// SVG plots of values over time.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "aimpath/core/types.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "aimpath/rehearsal/site.hpp"

namespace aimpath::rehearsal {

/// An RGB picture, row-major from the top, 3 bytes per pixel.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  Image() = default;
  Image(int w, int h);
  void set(int x, int y, const std::array<std::uint8_t, 3>& c);
};

/// The camera in W: position and the unit optical axis (path::pan_tilt_direction's
/// convention, turned into W), horizontal field of view; the picture's up is towards +z.
struct CameraView {
  Vec3 p_W = Vec3::Zero();
  Vec3 forward_W = -Vec3::UnitZ();
  double hfov_deg = 60.0;
  int width = 320, height = 240;
};

/// Where p_W appears in the camera's picture (pixels from the top-left); nullopt behind it.
std::optional<Eigen::Vector2d> project(const CameraView& camera, const Vec3& p_W);

/// Each pixel's ray through bvh (built over mesh, the site_mesh): a hit coloured by the
/// site's part there and shaded by its facing the camera, a miss in the water's colour.
Image render_camera(const raycast::Bvh& bvh, const TriangleMesh& mesh, const WorkSite& site,
                    const CameraView& camera);

/// An orthographic view of the region: top (x right, y up the picture) coloured by part and
/// shaded by height, or side (x right, z up) as the section of the site at y = section_y
/// (sand below the surface, water above). pixels_per_m scales both.
struct ViewRegion {
  double x_min = 0.0, x_max = 2.0, y_min = -1.0, y_max = 1.0, z_min = -2.0, z_max = 0.2;
};
Image render_top(const WorkSite& site, const ViewRegion& region, double pixels_per_m);
Image render_side(const WorkSite& site, const ViewRegion& region, double section_y, double pixels_per_m);

/// Maps a point in W to the picture of the top or side view.
Eigen::Vector2d top_pixel(const ViewRegion& region, double pixels_per_m, const Vec3& p_W);
Eigen::Vector2d side_pixel(const ViewRegion& region, double pixels_per_m, const Vec3& p_W);

/// A polyline through picture points, `thickness` pixels wide; points not finite break it.
void draw_polyline(Image& image, const std::vector<Eigen::Vector2d>& points, const std::array<std::uint8_t, 3>& colour,
                   int thickness = 2);

/// The PNG file's bytes (stb_image_write). Throws ProcessingError if encoding fails.
std::vector<std::uint8_t> encode_png(const Image& image);

/// One curve of a plot.
struct PlotSeries {
  std::string name;
  std::vector<double> values;  // one per time
  std::string colour = "#1f77b4";
};

/// A stretch of time marked on a plot (a phase of the run): shaded from t0 to t1 behind the
/// curves, named at the top where it is wide enough for its name.
struct PlotBand {
  std::string name;
  double t0 = 0.0, t1 = 0.0;
  std::string colour = "#eeeeee";
};

/// An SVG line plot over time: axes with ticks, the bands (clipped to the plot's time), one
/// polyline per series, a legend. t and every series' values have the same length (shorter
/// series are cut).
std::string svg_plot(const std::string& title, const std::string& y_label, const std::vector<double>& t,
                     const std::vector<PlotSeries>& series, const std::vector<PlotBand>& bands = {});

}  // namespace aimpath::rehearsal
