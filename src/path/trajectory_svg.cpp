#include "aimpath/path/trajectory_svg.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "aimpath/core/atomic_file.hpp"

namespace aimpath::path {
namespace {

using Box2 = Eigen::AlignedBox2d;
using Vec2d = Eigen::Vector2d;

// Layout in pixels.
constexpr double kMargin = 56.0;
constexpr double kLegendWidth = 110.0;
constexpr double kMaxTopHeight = 640.0;
constexpr double kProfileHeight = 220.0;
constexpr double kGap = 70.0;
// The top view shows the path with this much room around it (fraction of its extent,
// and at least this many metres), and never less than kMinExtent across.
constexpr double kPadFraction = 0.15;
constexpr double kPadMin = 0.05;
constexpr double kMinExtent = 0.2;
// Surface samples per trajectory interval in the profile.
constexpr int kProfileSubsamples = 4;
// Plane footprint: cells per side shaded by height.
constexpr int kPlaneCells = 24;

std::string num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", v);
  return buffer;
}

std::string label(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buffer;
}

std::string escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Viridis at five stops, linearly interpolated: perceptually ordered, readable in grey.
std::string colour(double t) {
  static constexpr std::array<std::array<double, 3>, 5> kStops{{{68, 1, 84},
                                                                 {59, 82, 139},
                                                                 {33, 145, 140},
                                                                 {94, 201, 98},
                                                                 {253, 231, 37}}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x",
                static_cast<int>(std::lround(kStops[i][0] + f * (kStops[i + 1][0] - kStops[i][0]))),
                static_cast<int>(std::lround(kStops[i][1] + f * (kStops[i + 1][1] - kStops[i][1]))),
                static_cast<int>(std::lround(kStops[i][2] + f * (kStops[i + 1][2] - kStops[i][2]))));
  return buffer;
}

// 1, 2 or 5 × 10^k, about range / count.
double nice_step(double range, int count) {
  const double raw = range / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

struct ShadedPolygon {
  std::vector<Vec2d> xy;
  double z = 0.0;
};

// What the picture needs from a surface.
struct SurfaceView {
  std::vector<ShadedPolygon> polygons;                             // top view
  std::function<std::optional<double>(double, double)> height_at;  // profile
  std::string caption;
  std::size_t omitted = 0;  // triangles in view not drawn (over max_triangles)
};

Box2 view_box(const Trajectory& trajectory, const Box2& fallback) {
  Box2 box;
  box.setEmpty();
  for (const auto& pt : trajectory.points) box.extend(pt.p.head<2>());
  for (const auto& t : trajectory.targets) box.extend(t.head<2>());
  if (box.isEmpty()) box = fallback;
  if (box.isEmpty()) box = Box2(Vec2d(-1, -1), Vec2d(1, 1));
  const Vec2d pad = (box.sizes() * kPadFraction).cwiseMax(Vec2d::Constant(kPadMin));
  box.min() -= pad;
  box.max() += pad;
  for (int k = 0; k < 2; ++k) {
    if (box.sizes()[k] < kMinExtent) {
      const double c = box.center()[k];
      box.min()[k] = c - kMinExtent / 2;
      box.max()[k] = c + kMinExtent / 2;
    }
  }
  return box;
}

std::string render(const Trajectory& trajectory, const Box2& box, const SurfaceView& surface,
                   const SvgOptions& options) {
  const double width = std::max(480, options.width_px);
  const double plot_w = width - 2 * kMargin - kLegendWidth;
  const double scale = std::min(plot_w / box.sizes().x(), kMaxTopHeight / box.sizes().y());
  const double top_w = box.sizes().x() * scale;
  const double top_h = box.sizes().y() * scale;
  const double top_x0 = kMargin, top_y0 = kMargin + 24;
  // Vehicle frame seen from above (z towards the viewer): x forward to the right, y left up.
  const auto sx = [&](double x) { return top_x0 + (x - box.min().x()) * scale; };
  const auto sy = [&](double y) { return top_y0 + (box.max().y() - y) * scale; };
  const double prof_x0 = kMargin, prof_y0 = top_y0 + top_h + kGap;
  const double prof_w = plot_w;
  const double height = prof_y0 + kProfileHeight + kMargin;

  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << num(width)
      << "\" height=\"" << num(height) << "\" viewBox=\"0 0 " << num(width) << ' ' << num(height)
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  const std::string title =
      options.title.empty() ? "aimpath " + to_string(trajectory.mode) + " trajectory: " +
                                  std::to_string(trajectory.points.size()) + " points"
                            : options.title;
  svg << "<text x=\"" << num(kMargin) << "\" y=\"" << num(kMargin - 20)
      << "\" font-size=\"16\" font-weight=\"bold\">" << escape(title) << "</text>\n";
  svg << "<text x=\"" << num(kMargin) << "\" y=\"" << num(kMargin) << "\">Top view (vehicle frame, "
      << "metres). " << escape(surface.caption) << "</text>\n";

  // Surface shaded by height.
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (const auto& poly : surface.polygons) {
    z_lo = std::min(z_lo, poly.z);
    z_hi = std::max(z_hi, poly.z);
  }
  const double z_span = z_hi > z_lo ? z_hi - z_lo : 1.0;
  svg << "<defs><clipPath id=\"top\"><rect x=\"" << num(top_x0) << "\" y=\"" << num(top_y0)
      << "\" width=\"" << num(top_w) << "\" height=\"" << num(top_h) << "\"/></clipPath></defs>\n";
  svg << "<g id=\"surface\" clip-path=\"url(#top)\" stroke-width=\"0.3\">\n";
  for (const auto& poly : surface.polygons) {
    const std::string c = colour((poly.z - z_lo) / z_span);
    svg << "<polygon fill=\"" << c << "\" stroke=\"" << c << "\" points=\"";
    for (const Vec2d& v : poly.xy) svg << num(sx(v.x())) << ',' << num(sy(v.y())) << ' ';
    svg << "\"/>\n";
  }
  svg << "</g>\n";
  svg << "<rect x=\"" << num(top_x0) << "\" y=\"" << num(top_y0) << "\" width=\"" << num(top_w)
      << "\" height=\"" << num(top_h) << "\" fill=\"none\" stroke=\"#444\"/>\n";

  // Colour legend: height z.
  if (!surface.polygons.empty()) {
    const double lx = top_x0 + top_w + 24, ly = top_y0 + 20, lh = std::min(200.0, top_h - 30);
    svg << "<defs><linearGradient id=\"zscale\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">";
    for (int i = 0; i <= 4; ++i) {
      svg << "<stop offset=\"" << i * 25 << "%\" stop-color=\"" << colour(i / 4.0) << "\"/>";
    }
    svg << "</linearGradient></defs>\n";
    svg << "<text x=\"" << num(lx) << "\" y=\"" << num(ly - 8) << "\">z (m)</text>\n";
    svg << "<rect x=\"" << num(lx) << "\" y=\"" << num(ly) << "\" width=\"16\" height=\""
        << num(std::max(lh, 20.0)) << "\" fill=\"url(#zscale)\" stroke=\"#444\"/>\n";
    svg << "<text x=\"" << num(lx + 22) << "\" y=\"" << num(ly + 10) << "\">" << label(z_hi)
        << "</text>\n";
    svg << "<text x=\"" << num(lx + 22) << "\" y=\"" << num(ly + std::max(lh, 20.0)) << "\">"
        << label(z_lo) << "</text>\n";
  }

  // The path; bridges (straight joins over gaps) dashed.
  const auto& pts = trajectory.points;
  std::size_t run = 0;
  while (run + 1 < pts.size()) {
    const bool bridge = pts[run + 1].bridge && pts[run].bridge;
    std::size_t end = run + 1;
    while (end + 1 < pts.size() && (pts[end + 1].bridge && pts[end].bridge) == bridge) ++end;
    svg << "<polyline class=\"path\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"2\""
        << (bridge ? " stroke-dasharray=\"6,4\"" : "") << " points=\"";
    for (std::size_t i = run; i <= end; ++i) svg << num(sx(pts[i].p.x())) << ',' << num(sy(pts[i].p.y())) << ' ';
    svg << "\"/>\n";
    run = end;
  }
  if (!pts.empty()) {
    svg << "<circle cx=\"" << num(sx(pts.front().p.x())) << "\" cy=\"" << num(sy(pts.front().p.y()))
        << "\" r=\"3\" fill=\"#d62728\"/>\n";
  } else {
    svg << "<text x=\"" << num(top_x0 + 10) << "\" y=\"" << num(top_y0 + 20)
        << "\">no trajectory points</text>\n";
  }
  // Targets, numbered from 1 as the operator gave them.
  for (std::size_t i = 0; i < trajectory.targets.size(); ++i) {
    const double x = sx(trajectory.targets[i].x()), y = sy(trajectory.targets[i].y());
    svg << "<g class=\"target\"><circle cx=\"" << num(x) << "\" cy=\"" << num(y)
        << "\" r=\"6\" fill=\"white\" stroke=\"black\" stroke-width=\"1.5\"/><text x=\"" << num(x + 8)
        << "\" y=\"" << num(y - 8) << "\" font-weight=\"bold\">A" << i + 1 << "</text></g>\n";
  }

  // Scale bar, about a fifth of the view.
  const double bar_m = nice_step(box.sizes().x(), 5);
  const double bar_x = top_x0 + 12, bar_y = top_y0 + top_h - 14;
  svg << "<g id=\"scale\"><rect x=\"" << num(bar_x - 4) << "\" y=\"" << num(bar_y - 18)
      << "\" width=\"" << num(bar_m * scale + 8) << "\" height=\"26\" fill=\"white\" "
      << "fill-opacity=\"0.8\"/><line x1=\"" << num(bar_x) << "\" y1=\"" << num(bar_y)
      << "\" x2=\"" << num(bar_x + bar_m * scale) << "\" y2=\"" << num(bar_y)
      << "\" stroke=\"black\" stroke-width=\"3\"/><text x=\"" << num(bar_x) << "\" y=\""
      << num(bar_y - 6) << "\">" << label(bar_m) << " m</text></g>\n";
  // Axes: x forward (right), y left (up).
  const double ax = top_x0 + top_w - 60, ay = top_y0 + top_h - 14;
  svg << "<g id=\"axes\" stroke=\"black\" stroke-width=\"1.5\">"
      << "<line x1=\"" << num(ax) << "\" y1=\"" << num(ay) << "\" x2=\"" << num(ax + 40) << "\" y2=\"" << num(ay) << "\"/>"
      << "<line x1=\"" << num(ax) << "\" y1=\"" << num(ay) << "\" x2=\"" << num(ax) << "\" y2=\"" << num(ay - 40) << "\"/>"
      << "<polygon points=\"" << num(ax + 40) << ',' << num(ay - 4) << ' ' << num(ax + 48) << ','
      << num(ay) << ' ' << num(ax + 40) << ',' << num(ay + 4) << "\"/>"
      << "<polygon points=\"" << num(ax - 4) << ',' << num(ay - 40) << ' ' << num(ax) << ','
      << num(ay - 48) << ' ' << num(ax + 4) << ',' << num(ay - 40) << "\"/></g>\n"
      << "<text x=\"" << num(ax + 20) << "\" y=\"" << num(ay - 6) << "\">x fwd</text>"
      << "<text x=\"" << num(ax + 6) << "\" y=\"" << num(ay - 44) << "\">y left</text>\n";
  if (surface.omitted > 0) {
    svg << "<text x=\"" << num(top_x0) << "\" y=\"" << num(top_y0 + top_h + 16) << "\">("
        << surface.omitted << " triangles in view not drawn)</text>\n";
  }

  // Section profile: z against s, the surface under the path.
  svg << "<text x=\"" << num(prof_x0) << "\" y=\"" << num(prof_y0 - 12)
      << "\">Section profile: height z against arc length s along the path (metres)</text>\n";
  std::vector<std::vector<Vec2d>> ground;  // runs of (s, z) where the surface exists
  double s_max = pts.empty() ? 1.0 : std::max(pts.back().s, 1e-9);
  double pz_lo = std::numeric_limits<double>::infinity(), pz_hi = -pz_lo;
  for (const auto& pt : pts) {
    pz_lo = std::min(pz_lo, pt.p.z());
    pz_hi = std::max(pz_hi, pt.p.z());
  }
  if (surface.height_at) {
    std::vector<Vec2d> current;
    const auto sample = [&](const Vec3& p, double s) {
      const auto z = surface.height_at(p.x(), p.y());
      if (z) {
        current.emplace_back(s, *z);
        pz_lo = std::min(pz_lo, *z);
        pz_hi = std::max(pz_hi, *z);
      } else if (!current.empty()) {
        ground.push_back(std::move(current));
        current.clear();
      }
    };
    for (std::size_t i = 0; i < pts.size(); ++i) {
      sample(pts[i].p, pts[i].s);
      if (i + 1 == pts.size()) break;
      for (int k = 1; k < kProfileSubsamples; ++k) {
        const double f = static_cast<double>(k) / kProfileSubsamples;
        sample((1 - f) * pts[i].p + f * pts[i + 1].p, (1 - f) * pts[i].s + f * pts[i + 1].s);
      }
    }
    if (!current.empty()) ground.push_back(std::move(current));
  }
  if (!(pz_hi >= pz_lo)) pz_lo = -1.0, pz_hi = 0.0;
  const double pad_z = std::max(0.1 * (pz_hi - pz_lo), 0.01);
  pz_lo -= pad_z;
  pz_hi += pad_z;
  const auto px = [&](double s) { return prof_x0 + s / s_max * prof_w; };
  const auto py = [&](double z) { return prof_y0 + (pz_hi - z) / (pz_hi - pz_lo) * kProfileHeight; };
  svg << "<rect x=\"" << num(prof_x0) << "\" y=\"" << num(prof_y0) << "\" width=\"" << num(prof_w)
      << "\" height=\"" << num(kProfileHeight) << "\" fill=\"#f7f7f7\" stroke=\"#444\"/>\n";
  // Ticks.
  const double s_step = nice_step(s_max, 6), z_step = nice_step(pz_hi - pz_lo, 4);
  svg << "<g id=\"ticks\" stroke=\"#ccc\">";
  for (double s = 0; s <= s_max + 1e-9 * s_max; s += s_step) {
    svg << "<line x1=\"" << num(px(s)) << "\" y1=\"" << num(prof_y0) << "\" x2=\"" << num(px(s))
        << "\" y2=\"" << num(prof_y0 + kProfileHeight) << "\"/>";
  }
  for (double z = std::ceil(pz_lo / z_step) * z_step; z <= pz_hi; z += z_step) {
    svg << "<line x1=\"" << num(prof_x0) << "\" y1=\"" << num(py(z)) << "\" x2=\""
        << num(prof_x0 + prof_w) << "\" y2=\"" << num(py(z)) << "\"/>";
  }
  svg << "</g>\n<g id=\"tick-labels\" font-size=\"10\">";
  for (double s = 0; s <= s_max + 1e-9 * s_max; s += s_step) {
    svg << "<text x=\"" << num(px(s) - 6) << "\" y=\"" << num(prof_y0 + kProfileHeight + 14) << "\">"
        << label(s) << "</text>";
  }
  for (double z = std::ceil(pz_lo / z_step) * z_step; z <= pz_hi; z += z_step) {
    svg << "<text x=\"" << num(prof_x0 - 44) << "\" y=\"" << num(py(z) + 4) << "\">" << label(z)
        << "</text>";
  }
  svg << "</g>\n";
  svg << "<text x=\"" << num(prof_x0 + prof_w / 2) << "\" y=\"" << num(prof_y0 + kProfileHeight + 32)
      << "\">s (m)</text><text x=\"" << num(prof_x0 - 48) << "\" y=\"" << num(prof_y0 - 2)
      << "\">z (m)</text>\n";
  for (const auto& g : ground) {
    svg << "<polygon class=\"ground\" fill=\"#c8b48c\" stroke=\"#7a6440\" points=\"";
    svg << num(px(g.front().x())) << ',' << num(prof_y0 + kProfileHeight) << ' ';
    for (const Vec2d& v : g) svg << num(px(v.x())) << ',' << num(py(v.y())) << ' ';
    svg << num(px(g.back().x())) << ',' << num(prof_y0 + kProfileHeight) << "\"/>\n";
  }
  if (pts.size() >= 2) {
    svg << "<polyline class=\"profile\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"2\" points=\"";
    for (const auto& pt : pts) svg << num(px(pt.s)) << ',' << num(py(pt.p.z())) << ' ';
    svg << "\"/>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace

std::string trajectory_svg(const Trajectory& trajectory, const MeshSurface& surface,
                           const SvgOptions& options) {
  const Box2 mesh_box(surface.bounds.min().head<2>(), surface.bounds.max().head<2>());
  const Box2 box = view_box(trajectory, mesh_box);
  SurfaceView view;
  std::vector<std::uint32_t> in_view;
  for (std::uint32_t f = 0; f < surface.mesh.faces.size(); ++f) {
    Box2 tri;
    tri.setEmpty();
    for (std::uint32_t v : surface.mesh.faces[f]) tri.extend(surface.mesh.vertices[v].head<2>());
    if (tri.intersects(box)) in_view.push_back(f);
  }
  const std::size_t limit = std::max<std::size_t>(1, options.max_triangles);
  const std::size_t stride = (in_view.size() + limit - 1) / limit;
  for (std::size_t i = 0; i < in_view.size(); i += std::max<std::size_t>(1, stride)) {
    const Face& face = surface.mesh.faces[in_view[i]];
    ShadedPolygon poly;
    for (std::uint32_t v : face) {
      poly.xy.push_back(surface.mesh.vertices[v].head<2>());
      poly.z += surface.mesh.vertices[v].z() / 3.0;
    }
    view.polygons.push_back(std::move(poly));
  }
  view.omitted = in_view.size() - view.polygons.size();
  view.height_at = [&surface](double x, double y) -> std::optional<double> {
    const auto hit = topmost_hit(surface, x, y);
    if (!hit) return std::nullopt;
    return hit->point.z();
  };
  view.caption = "Mesh: " + std::to_string(surface.mesh.num_faces()) + " triangles, shaded by height.";
  return render(trajectory, box, view, options);
}

std::string trajectory_svg(const Trajectory& trajectory, const Plane& plane,
                           const SvgOptions& options) {
  const Box2 box = view_box(trajectory, Box2());
  SurfaceView view;
  // Heights along z exist only where the plane is not vertical.
  const bool projectable = std::abs(plane.m.z()) > 1e-9;
  const auto height = [plane](double x, double y) {
    return (plane.d - plane.m.x() * x - plane.m.y() * y) / plane.m.z();
  };
  if (projectable) {
    const Vec2d cell = box.sizes() / kPlaneCells;
    for (int i = 0; i < kPlaneCells; ++i) {
      for (int j = 0; j < kPlaneCells; ++j) {
        const Vec2d lo = box.min() + Vec2d(i * cell.x(), j * cell.y());
        ShadedPolygon poly;
        poly.xy = {lo, lo + Vec2d(cell.x(), 0), lo + cell, lo + Vec2d(0, cell.y())};
        const Vec2d c = lo + cell / 2;
        poly.z = height(c.x(), c.y());
        view.polygons.push_back(std::move(poly));
      }
    }
    view.height_at = [height](double x, double y) -> std::optional<double> { return height(x, y); };
  }
  std::ostringstream caption;
  caption.precision(4);
  caption << "Plane m = (" << plane.m.x() << ", " << plane.m.y() << ", " << plane.m.z()
          << "), d = " << plane.d << " m, shaded by height.";
  view.caption = caption.str();
  return render(trajectory, box, view, options);
}

void write_svg(const std::filesystem::path& path, const std::string& svg) {
  write_file_atomic(path, [&](std::ostream& out) { out << svg; }, /*binary=*/true);
}

}  // namespace aimpath::path
