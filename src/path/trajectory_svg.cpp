#include "aimpath/path/trajectory_svg.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"

namespace aimpath::path {
namespace {

using Box2 = Eigen::AlignedBox2d;
using Vec2d = Eigen::Vector2d;

// Layout in pixels.
constexpr double kMargin = 56.0;
constexpr double kLegendWidth = 110.0;  // the colour bar's column right of the top view
constexpr double kMaxTopHeight = 560.0;
constexpr double kProfileMinHeight = 110.0;
constexpr double kProfileMaxHeight = 300.0;
constexpr double kGap = 70.0;
constexpr double kFont = 12.0;
// Approach arrows: length of a unit vector in the profile's plane, and automatic spacing.
constexpr double kArrowPx = 30.0;
constexpr double kArrowSpacingPx = 40.0;
// The top view shows the path with this much room around it (fraction of its extent,
// and at least this many metres), and never less than kMinExtent across.
constexpr double kPadFraction = 0.15;
constexpr double kPadMin = 0.05;
constexpr double kMinExtent = 0.2;
// Surface samples per trajectory interval in the profile.
constexpr int kProfileSubsamples = 4;
// Colours: the path without an arm; reachable / not (Okabe–Ito, told apart by the
// colour-blind too); the ground in the profile.
constexpr const char* kPathColour = "#d62728";
constexpr const char* kReachColour = "#009e73";
constexpr const char* kNoReachColour = "#d55e00";
constexpr const char* kApproachColour = "#1f3b73";

std::string num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", std::abs(v) < 0.005 ? 0.0 : v);
  return buffer;
}

std::string label(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buffer;
}

// A tick's value with as many decimals as its step needs.
std::string tick_label(double v, double step) {
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 9);
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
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
// The colour bar's gradient has the same stops, so the bar is the key to the raster.
constexpr std::array<std::array<double, 3>, 5> kStops{
    {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};

std::array<std::uint8_t, 3> rgb(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  std::array<std::uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[k] = static_cast<std::uint8_t>(std::lround(kStops[i][k] + f * (kStops[i + 1][k] - kStops[i][k])));
  return c;
}

std::string colour(double t) {
  const auto c = rgb(t);
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buffer;
}

// 1, 2 or 5 × 10^k, about range / count.
double nice_step(double range, int count) {
  const double raw = std::max(range, 1e-12) / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = bytes[i];
    const std::uint32_t b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    const std::uint32_t b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t v = b0 << 16 | b1 << 8 | b2;
    out += kDigits[v >> 18 & 63];
    out += kDigits[v >> 12 & 63];
    out += i + 1 < bytes.size() ? kDigits[v >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? kDigits[v & 63] : '=';
  }
  return out;
}

// Greedy label placement: a label's box is 0.62 em per character (bold sans-serif digits
// and capitals) by 1.05 em, its baseline 0.8 em below its top. Each label takes the first of a few candidate positions around
// its anchor whose box meets no box already taken (markers, earlier labels, fixed parts)
// and lies inside its view; failing that, the candidate that overlaps least.
struct Rect {
  double x0, y0, x1, y1;
  bool intersects(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
  double overlap(const Rect& o) const {
    return std::max(0.0, std::min(x1, o.x1) - std::max(x0, o.x0)) *
           std::max(0.0, std::min(y1, o.y1) - std::max(y0, o.y0));
  }
};

class LabelPlacer {
 public:
  void take(const Rect& r) { taken_.push_back(r); }

  // Returns the baseline position for `text` near the marker at (x, y) of radius r.
  Vec2d place(double x, double y, double r, std::size_t chars, const Rect& inside) {
    const double w = 0.62 * kFont * static_cast<double>(chars), h = 1.05 * kFont;
    std::optional<Rect> best;
    double best_cost = std::numeric_limits<double>::infinity();
    for (double d : {r + 3.0, r + 12.0, r + 24.0, r + 40.0}) {
      // Right-up, left-up, right-down, left-down, up, down, right, left.
      const std::array<Vec2d, 8> corners{{{x + d * 0.7, y - d * 0.7 - h},
                                          {x - d * 0.7 - w, y - d * 0.7 - h},
                                          {x + d * 0.7, y + d * 0.7},
                                          {x - d * 0.7 - w, y + d * 0.7},
                                          {x - w / 2, y - d - h},
                                          {x - w / 2, y + d},
                                          {x + d, y - h / 2},
                                          {x - d - w, y - h / 2}}};
      for (const Vec2d& c : corners) {
        const Rect box{c.x(), c.y(), c.x() + w, c.y() + h};
        double cost = 0.0;
        for (const Rect& t : taken_) cost += box.overlap(t);
        if (box.x0 < inside.x0 || box.y0 < inside.y0 || box.x1 > inside.x1 || box.y1 > inside.y1)
          cost += 1e6;
        if (cost == 0.0) {
          taken_.push_back(box);
          return baseline(box);
        }
        if (cost < best_cost) best_cost = cost, best = box;
      }
    }
    taken_.push_back(*best);
    return baseline(*best);
  }

 private:
  static Vec2d baseline(const Rect& box) { return {box.x0, box.y0 + 0.8 * kFont}; }
  std::vector<Rect> taken_;
};

std::string text_label(const Vec2d& at, const std::string& text) {
  return "<text class=\"label\" x=\"" + num(at.x()) + "\" y=\"" + num(at.y()) +
         "\" font-weight=\"bold\">" + escape(text) + "</text>";
}

struct ShadedPolygon {
  std::vector<Vec2d> xy;
  double z = 0.0;
};

// What the picture needs from a surface.
struct SurfaceView {
  std::vector<ShadedPolygon> polygons;  // top view as triangles (sparse meshes)
  bool raster = false;                  // top view as a height raster from height_at
  std::function<std::optional<double>(double, double)> height_at;  // raster and profile
  std::string caption;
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

// h_i: the horizontal distance travelled along the path up to point i.
std::vector<double> horizontal_distance(const std::vector<TrajectoryPoint>& pts) {
  std::vector<double> h(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) h[i] = h[i - 1] + (pts[i].p - pts[i - 1].p).head<2>().norm();
  return h;
}

// The unit horizontal direction of travel at point i: towards the nearest points before
// and after it that are horizontally apart (a vertical wall has none at its own xy); the
// tool's n, then +x, where the path never moves horizontally.
Vec2d horizontal_direction(const std::vector<TrajectoryPoint>& pts, std::size_t i) {
  constexpr double kApart = 1e-9;
  for (std::size_t reach = 1; reach < pts.size(); ++reach) {
    const std::size_t lo = i >= reach ? i - reach : 0, hi = std::min(pts.size() - 1, i + reach);
    const Vec2d d = (pts[hi].p - pts[lo].p).head<2>();
    if (d.norm() > kApart) return d.normalized();
    if (lo == 0 && hi == pts.size() - 1) break;
  }
  const Vec2d n = pts[i].n.head<2>();
  return n.norm() > kApart ? Vec2d(n.normalized()) : Vec2d(1.0, 0.0);
}

void draw_hatch_defs(std::ostringstream& svg) {
  svg << "<defs><pattern id=\"nosurface\" width=\"8\" height=\"8\" patternUnits=\"userSpaceOnUse\" "
      << "patternTransform=\"rotate(45)\"><rect width=\"8\" height=\"8\" fill=\"#f2f2f2\"/>"
      << "<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"8\" stroke=\"#bbb\" stroke-width=\"3\"/></pattern>"
      << "<marker id=\"arrowhead\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" markerWidth=\"6\" "
      << "markerHeight=\"6\" orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"" << kApproachColour
      << "\"/></marker></defs>\n";
}

// The path as polylines, one per run of equal style: bridges dashed, and by reach.
void draw_path(std::ostringstream& svg, const std::vector<TrajectoryPoint>& pts, const SvgOptions& options,
               const std::function<Vec2d(std::size_t)>& at, const char* cls) {
  const auto style = [&](std::size_t i) {  // of the interval i → i + 1
    const int bridge = pts[i].bridge && pts[i + 1].bridge ? 1 : 0;
    int reach = 0;
    if (options.reach) reach = options.reach->reachable[i] && options.reach->reachable[i + 1] ? 1 : 2;
    return bridge * 4 + reach;
  };
  std::size_t run = 0;
  while (run + 1 < pts.size()) {
    const int s = style(run);
    std::size_t end = run + 1;
    while (end + 1 < pts.size() && style(end) == s) ++end;
    const bool bridge = s >= 4;
    const int reach = s % 4;
    const char* stroke = reach == 0 ? kPathColour : reach == 1 ? kReachColour : kNoReachColour;
    svg << "<polyline class=\"" << cls << (bridge ? " bridge" : "")
        << (reach == 1 ? " reachable" : reach == 2 ? " unreachable" : "") << "\" fill=\"none\" stroke=\""
        << stroke << "\" stroke-width=\"" << (reach ? 3 : 2) << "\""
        << (bridge ? " stroke-dasharray=\"6,4\"" : "") << " points=\"";
    for (std::size_t i = run; i <= end; ++i) {
      const Vec2d q = at(i);
      svg << num(q.x()) << ',' << num(q.y()) << ' ';
    }
    svg << "\"/>\n";
    run = end;
  }
}

// The height raster: one vertical ray per cell, coloured on [z_lo, z_hi]; cells without
// surface transparent. Returns the <image> element.
std::string raster_image(const SurfaceView& surface, const Box2& box, double x0, double y0, double w,
                         double h, int cell_px, double z_lo, double z_hi,
                         const std::vector<std::optional<double>>& z, int cols, int rows) {
  std::vector<unsigned char> rgba(static_cast<std::size_t>(cols) * rows * 4, 0);
  const double span = z_hi > z_lo ? z_hi - z_lo : 1.0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const auto& value = z[static_cast<std::size_t>(r) * cols + c];
      if (!value) continue;
      const auto px = rgb((*value - z_lo) / span);
      unsigned char* out = &rgba[(static_cast<std::size_t>(r) * cols + c) * 4];
      out[0] = px[0], out[1] = px[1], out[2] = px[2], out[3] = 255;
    }
  }
  std::vector<unsigned char> png;
  const auto append = [](void* context, void* data, int size) {
    auto* bytes = static_cast<std::vector<unsigned char>*>(context);
    bytes->insert(bytes->end(), static_cast<unsigned char*>(data), static_cast<unsigned char*>(data) + size);
  };
  if (!stbi_write_png_to_func(append, &png, cols, rows, 4, rgba.data(), cols * 4)) return {};
  (void)surface;
  (void)cell_px;
  std::ostringstream e;
  e << "<image id=\"height-raster\" x=\"" << num(x0) << "\" y=\"" << num(y0) << "\" width=\"" << num(w)
    << "\" height=\"" << num(h) << "\" preserveAspectRatio=\"none\" data-extent-m=\"" << box.min().x() << ' '
    << box.min().y() << ' ' << box.max().x() << ' ' << box.max().y()
    << "\" xlink:href=\"data:image/png;base64," << base64(png) << "\"/>\n";
  return e.str();
}

std::string render(const Trajectory& trajectory, const Box2& box, const SurfaceView& surface,
                   const SvgOptions& options) {
  const auto& pts = trajectory.points;
  if (options.reach && options.reach->reachable.size() != pts.size()) {
    throw InputError("trajectory picture: reach given for " + std::to_string(options.reach->reachable.size()) +
                     " points, the trajectory has " + std::to_string(pts.size()));
  }
  const double width = std::max(480, options.width_px);
  const double plot_w = width - 2 * kMargin - kLegendWidth;
  const double scale = std::min(plot_w / box.sizes().x(), kMaxTopHeight / box.sizes().y());
  const double top_w = box.sizes().x() * scale;
  const double top_h = box.sizes().y() * scale;
  const double top_x0 = kMargin, top_y0 = kMargin + 24;
  // Vehicle frame seen from above (z towards the viewer): x forward to the right, y left up.
  const auto sx = [&](double x) { return top_x0 + (x - box.min().x()) * scale; };
  const auto sy = [&](double y) { return top_y0 + (box.max().y() - y) * scale; };
  const Rect top_rect{top_x0, top_y0, top_x0 + top_w, top_y0 + top_h};
  LabelPlacer labels;

  // The surface's heights in the top view: from the triangles, or sampled per raster cell.
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (const auto& poly : surface.polygons) z_lo = std::min(z_lo, poly.z), z_hi = std::max(z_hi, poly.z);
  const int cell_px = std::max(1, options.raster_cell_px);
  const int cols = std::max(1, static_cast<int>(std::ceil(top_w / cell_px)));
  const int rows = std::max(1, static_cast<int>(std::ceil(top_h / cell_px)));
  std::vector<std::optional<double>> raster_z;
  if (surface.raster && surface.height_at) {
    raster_z.resize(static_cast<std::size_t>(cols) * rows);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const double x = box.min().x() + (c + 0.5) / cols * box.sizes().x();
        const double y = box.max().y() - (r + 0.5) / rows * box.sizes().y();
        auto& value = raster_z[static_cast<std::size_t>(r) * cols + c];
        value = surface.height_at(x, y);
        if (value && !std::isfinite(*value)) value.reset();
        if (value) z_lo = std::min(z_lo, *value), z_hi = std::max(z_hi, *value);
      }
    }
  }
  const bool shaded = z_hi >= z_lo;
  if (shaded && !(z_hi > z_lo)) z_lo -= 0.005, z_hi += 0.005;
  const double z_span = shaded ? z_hi - z_lo : 1.0;

  // The profile: z against h in the path's vertical plane, at one scale for both unless
  // the relief is too flat to see (then heights are exaggerated by a round factor).
  const std::vector<double> h = horizontal_distance(pts);
  const double h_max = pts.empty() ? 0.0 : h.back();
  std::vector<std::vector<Vec2d>> ground;  // runs of (h, z) where the surface exists
  std::vector<std::pair<double, double>> no_surface;  // h intervals without
  double pz_lo = std::numeric_limits<double>::infinity(), pz_hi = -pz_lo;
  for (const auto& pt : pts) pz_lo = std::min(pz_lo, pt.p.z()), pz_hi = std::max(pz_hi, pt.p.z());
  for (const Vec3& t : trajectory.targets) pz_lo = std::min(pz_lo, t.z()), pz_hi = std::max(pz_hi, t.z());
  if (surface.height_at && !pts.empty()) {
    std::vector<Vec2d> current;
    std::optional<double> missing_since;
    double last_hit_h = 0.0;
    const auto sample = [&](const Vec3& p, double hh) {
      const auto z = surface.height_at(p.x(), p.y());
      if (z && std::isfinite(*z)) {
        if (missing_since) no_surface.emplace_back(current.empty() && ground.empty() ? *missing_since : last_hit_h, hh);
        missing_since.reset();
        current.emplace_back(hh, *z);
        last_hit_h = hh;
        pz_lo = std::min(pz_lo, *z);
        pz_hi = std::max(pz_hi, *z);
      } else {
        if (!missing_since) missing_since = hh;
        if (!current.empty()) ground.push_back(std::move(current)), current.clear();
      }
    };
    for (std::size_t i = 0; i < pts.size(); ++i) {
      sample(pts[i].p, h[i]);
      if (i + 1 == pts.size()) break;
      for (int k = 1; k < kProfileSubsamples; ++k) {
        const double f = static_cast<double>(k) / kProfileSubsamples;
        sample((1 - f) * pts[i].p + f * pts[i + 1].p, (1 - f) * h[i] + f * h[i + 1]);
      }
    }
    if (!current.empty()) ground.push_back(std::move(current));
    if (missing_since) no_surface.emplace_back(ground.empty() ? *missing_since : last_hit_h, h_max);
  }
  if (!(pz_hi >= pz_lo)) pz_lo = -1.0, pz_hi = 0.0;
  const double pad_z = std::max(0.1 * (pz_hi - pz_lo), 0.01);
  pz_lo -= pad_z;
  pz_hi += pad_z;
  const double h_span = std::max(h_max, 1e-6);
  const double prof_scale = std::min(plot_w / h_span, kProfileMaxHeight / (pz_hi - pz_lo));
  double exaggeration = 1.0;
  if ((pz_hi - pz_lo) * prof_scale < kProfileMinHeight) {
    for (double e : {2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0}) {
      exaggeration = e;
      if ((pz_hi - pz_lo) * prof_scale * e >= kProfileMinHeight) break;
    }
  }
  const double prof_h = std::min(kProfileMaxHeight, (pz_hi - pz_lo) * prof_scale * exaggeration);
  const double prof_w = h_span * prof_scale;
  const double prof_x0 = kMargin, prof_y0 = top_y0 + top_h + kGap;
  const auto px = [&](double hh) { return prof_x0 + hh * prof_scale; };
  const auto py = [&](double z) { return prof_y0 + (pz_hi - z) / (pz_hi - pz_lo) * prof_h; };
  const Rect prof_rect{prof_x0, prof_y0, prof_x0 + prof_w, prof_y0 + prof_h};

  // Legend rows below the profile.
  struct Entry { std::string id, text; };
  std::vector<Entry> entries;
  const bool any_bridge = std::any_of(pts.begin(), pts.end(), [](const TrajectoryPoint& p) { return p.bridge; });
  if (options.reach) {
    const auto& r = options.reach->reachable;
    const auto k = std::count(r.begin(), r.end(), true);
    entries.push_back({"legend-reachable", "reachable by " + options.reach->arm + " (" + std::to_string(k) +
                                               " of " + std::to_string(r.size()) + " points)"});
    entries.push_back({"legend-unreachable", "not reachable by " + options.reach->arm});
  } else {
    entries.push_back({"legend-path", "tool path (no arm given: reach not shown)"});
  }
  if (any_bridge) entries.push_back({"legend-bridge", "bridge: straight over a gap, off the surface"});
  const bool any_missing = !no_surface.empty() || !surface.polygons.empty() ||
                           std::any_of(raster_z.begin(), raster_z.end(), [](const auto& z) { return !z; });
  if (any_missing) entries.push_back({"legend-no-surface", "no surface seen (hidden flank, hole, outside the scan)"});
  entries.push_back({"legend-target", "target A_i (camera ray on the surface)"});
  entries.push_back({"legend-approach", "tool approach axis a (into the surface)"});
  if (surface.height_at) entries.push_back({"legend-ground", "surface under the path (profile)"});
  const double legend_y0 = prof_y0 + prof_h + 52;
  const int legend_rows = static_cast<int>((entries.size() + 1) / 2);
  const double height = legend_y0 + legend_rows * 20.0 + kMargin / 2;

  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" "
      << "version=\"1.1\" width=\"" << num(width) << "\" height=\"" << num(height) << "\" viewBox=\"0 0 "
      << num(width) << ' ' << num(height) << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  draw_hatch_defs(svg);
  const std::string title =
      options.title.empty() ? "aimpath " + to_string(trajectory.mode) + " trajectory: " +
                                  std::to_string(pts.size()) + " points"
                            : options.title;
  svg << "<text x=\"" << num(kMargin) << "\" y=\"" << num(kMargin - 20)
      << "\" font-size=\"16\" font-weight=\"bold\">" << escape(title) << "</text>\n";
  svg << "<text x=\"" << num(kMargin) << "\" y=\"" << num(kMargin) << "\">Top view (vehicle frame, "
      << "metres). " << escape(surface.caption) << "</text>\n";

  // Top view: no surface hatched, then the surface over it.
  svg << "<defs><clipPath id=\"top\"><rect x=\"" << num(top_x0) << "\" y=\"" << num(top_y0)
      << "\" width=\"" << num(top_w) << "\" height=\"" << num(top_h) << "\"/></clipPath></defs>\n";
  if (surface.height_at || !surface.polygons.empty()) {  // the path alone: no surface to miss
    svg << "<rect x=\"" << num(top_x0) << "\" y=\"" << num(top_y0) << "\" width=\"" << num(top_w)
        << "\" height=\"" << num(top_h) << "\" fill=\"url(#nosurface)\"/>\n";
  }
  svg << "<g id=\"surface\" clip-path=\"url(#top)\" stroke-width=\"0.3\">\n";
  for (const auto& poly : surface.polygons) {
    const std::string c = colour((poly.z - z_lo) / z_span);
    svg << "<polygon fill=\"" << c << "\" stroke=\"" << c << "\" points=\"";
    for (const Vec2d& v : poly.xy) svg << num(sx(v.x())) << ',' << num(sy(v.y())) << ' ';
    svg << "\"/>\n";
  }
  if (!raster_z.empty() && shaded) {
    svg << raster_image(surface, box, top_x0, top_y0, top_w, top_h, cell_px, z_lo, z_hi, raster_z, cols, rows);
  }
  svg << "</g>\n";
  svg << "<rect x=\"" << num(top_x0) << "\" y=\"" << num(top_y0) << "\" width=\"" << num(top_w)
      << "\" height=\"" << num(top_h) << "\" fill=\"none\" stroke=\"#444\"/>\n";

  // Colour bar: height z, with round ticks.
  if (shaded) {
    const double lx = top_x0 + top_w + 24, ly = top_y0 + 20, lh = std::max(60.0, std::min(200.0, top_h - 30));
    svg << "<defs><linearGradient id=\"zscale\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">";
    for (int i = 0; i <= 4; ++i) {
      svg << "<stop offset=\"" << i * 25 << "%\" stop-color=\"" << colour(i / 4.0) << "\"/>";
    }
    svg << "</linearGradient></defs>\n";
    svg << "<g id=\"colour-bar\" data-z-range-m=\"" << z_lo << ' ' << z_hi << "\"><text x=\"" << num(lx)
        << "\" y=\"" << num(ly - 8) << "\">z (m)</text>\n";
    svg << "<rect x=\"" << num(lx) << "\" y=\"" << num(ly) << "\" width=\"16\" height=\"" << num(lh)
        << "\" fill=\"url(#zscale)\" stroke=\"#444\"/>\n";
    const double step = nice_step(z_hi - z_lo, 4);
    for (double z = std::ceil(z_lo / step) * step; z <= z_hi + 1e-9 * step; z += step) {
      const double y = ly + (z_hi - z) / z_span * lh;
      svg << "<line x1=\"" << num(lx + 16) << "\" y1=\"" << num(y) << "\" x2=\"" << num(lx + 20) << "\" y2=\""
          << num(y) << "\" stroke=\"#444\"/><text x=\"" << num(lx + 22) << "\" y=\"" << num(y + 4) << "\">"
          << tick_label(z, step) << "</text>\n";
    }
    svg << "</g>\n";
  }

  const auto top_at = [&](std::size_t i) { return Vec2d(sx(pts[i].p.x()), sy(pts[i].p.y())); };
  const auto prof_at = [&](std::size_t i) { return Vec2d(px(h[i]), py(pts[i].p.z())); };
  // Fixed parts of the top view first, so labels keep clear of them.
  const double bar_m = nice_step(box.sizes().x(), 5);
  const double bar_x = top_x0 + 12, bar_y = top_y0 + top_h - 14;
  labels.take({bar_x - 4, bar_y - 18, bar_x + bar_m * scale + 4, bar_y + 8});
  const double ax = top_x0 + top_w - 60, ay = top_y0 + top_h - 14;
  labels.take({ax - 6, ay - 56, ax + 58, ay + 6});
  std::vector<Vec2d> target_top, target_prof;
  std::vector<double> target_h;
  for (const Vec3& t : trajectory.targets) {
    target_top.emplace_back(sx(t.x()), sy(t.y()));
    labels.take({target_top.back().x() - 6, target_top.back().y() - 6, target_top.back().x() + 6,
                 target_top.back().y() + 6});
    // Where the target lies along the path: h at the path's nearest point to it.
    double best = std::numeric_limits<double>::infinity(), best_h = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      double f = 0.0;
      Vec3 q = pts[i].p;
      if (i + 1 < pts.size()) {
        const Vec3 d = pts[i + 1].p - pts[i].p;
        f = d.squaredNorm() > 0 ? std::clamp((t - pts[i].p).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
        q = pts[i].p + f * d;
      }
      const double dist = (t - q).norm();
      if (dist < best) best = dist, best_h = i + 1 < pts.size() ? h[i] + f * (h[i + 1] - h[i]) : h[i];
    }
    target_h.push_back(best_h);
    target_prof.emplace_back(px(best_h), py(t.z()));
    labels.take({target_prof.back().x() - 6, target_prof.back().y() - 6, target_prof.back().x() + 6,
                 target_prof.back().y() + 6});
  }

  // Scale bar, about a fifth of the view.
  svg << "<g id=\"scale\"><rect x=\"" << num(bar_x - 4) << "\" y=\"" << num(bar_y - 18)
      << "\" width=\"" << num(bar_m * scale + 8) << "\" height=\"26\" fill=\"white\" "
      << "fill-opacity=\"0.8\"/><line x1=\"" << num(bar_x) << "\" y1=\"" << num(bar_y)
      << "\" x2=\"" << num(bar_x + bar_m * scale) << "\" y2=\"" << num(bar_y)
      << "\" stroke=\"black\" stroke-width=\"3\"/><text x=\"" << num(bar_x) << "\" y=\""
      << num(bar_y - 6) << "\">" << label(bar_m) << " m</text></g>\n";
  // Axes: x forward (right), y left (up), on a white ground.
  svg << "<g id=\"axes\"><rect x=\"" << num(ax - 6) << "\" y=\"" << num(ay - 56) << "\" width=\"64\" "
      << "height=\"62\" fill=\"white\" fill-opacity=\"0.8\"/><g stroke=\"black\" stroke-width=\"1.5\">"
      << "<line x1=\"" << num(ax) << "\" y1=\"" << num(ay) << "\" x2=\"" << num(ax + 40) << "\" y2=\"" << num(ay) << "\"/>"
      << "<line x1=\"" << num(ax) << "\" y1=\"" << num(ay) << "\" x2=\"" << num(ax) << "\" y2=\"" << num(ay - 40) << "\"/>"
      << "<polygon points=\"" << num(ax + 40) << ',' << num(ay - 4) << ' ' << num(ax + 48) << ','
      << num(ay) << ' ' << num(ax + 40) << ',' << num(ay + 4) << "\"/>"
      << "<polygon points=\"" << num(ax - 4) << ',' << num(ay - 40) << ' ' << num(ax) << ','
      << num(ay - 48) << ' ' << num(ax + 4) << ',' << num(ay - 40) << "\"/></g>"
      << "<text x=\"" << num(ax + 12) << "\" y=\"" << num(ay - 6) << "\">x fwd</text>"
      << "<text x=\"" << num(ax + 6) << "\" y=\"" << num(ay - 44) << "\">y left</text></g>\n";

  draw_path(svg, pts, options, top_at, "path");
  if (!pts.empty()) {
    svg << "<circle cx=\"" << num(sx(pts.front().p.x())) << "\" cy=\"" << num(sy(pts.front().p.y()))
        << "\" r=\"3\" fill=\"" << kPathColour << "\"/>\n";
  } else {
    svg << "<text x=\"" << num(top_x0 + 10) << "\" y=\"" << num(top_y0 + 20)
        << "\">no trajectory points</text>\n";
  }
  // Targets, numbered from 1 as the operator gave them.
  for (std::size_t i = 0; i < target_top.size(); ++i) {
    const std::string name = "A" + std::to_string(i + 1);
    const Vec2d at = labels.place(target_top[i].x(), target_top[i].y(), 6, name.size(), top_rect);
    svg << "<g class=\"target\"><circle cx=\"" << num(target_top[i].x()) << "\" cy=\"" << num(target_top[i].y())
        << "\" r=\"6\" fill=\"white\" stroke=\"black\" stroke-width=\"1.5\"/>" << text_label(at, name) << "</g>\n";
  }

  // Section profile.
  svg << "<text x=\"" << num(prof_x0) << "\" y=\"" << num(prof_y0 - 12)
      << "\">Section profile in the path's vertical plane: height z against horizontal distance h "
      << "along the path (metres" << (exaggeration > 1 ? ", heights ×" + label(exaggeration) : std::string())
      << ")</text>\n";
  svg << "<rect x=\"" << num(prof_x0) << "\" y=\"" << num(prof_y0) << "\" width=\"" << num(prof_w)
      << "\" height=\"" << num(prof_h) << "\" fill=\"#fbfbfb\" stroke=\"#444\"/>\n";
  for (const auto& [a, b] : no_surface) {
    svg << "<rect class=\"no-surface\" x=\"" << num(px(a)) << "\" y=\"" << num(prof_y0) << "\" width=\""
        << num(px(b) - px(a)) << "\" height=\"" << num(prof_h) << "\" fill=\"url(#nosurface)\"/>\n";
  }
  const double h_step = nice_step(h_span, 6), z_step = nice_step(pz_hi - pz_lo, 4);
  svg << "<g id=\"ticks\" stroke=\"#ddd\">";
  for (double s = 0; s <= h_span * (1 + 1e-9); s += h_step) {
    svg << "<line x1=\"" << num(px(s)) << "\" y1=\"" << num(prof_y0) << "\" x2=\"" << num(px(s))
        << "\" y2=\"" << num(prof_y0 + prof_h) << "\"/>";
  }
  for (double z = std::ceil(pz_lo / z_step) * z_step; z <= pz_hi; z += z_step) {
    svg << "<line x1=\"" << num(prof_x0) << "\" y1=\"" << num(py(z)) << "\" x2=\""
        << num(prof_x0 + prof_w) << "\" y2=\"" << num(py(z)) << "\"/>";
  }
  svg << "</g>\n<g id=\"tick-labels\" font-size=\"10\">";
  for (double s = 0; s <= h_span * (1 + 1e-9); s += h_step) {
    svg << "<text x=\"" << num(px(s) - 6) << "\" y=\"" << num(prof_y0 + prof_h + 14) << "\">" << tick_label(s, h_step)
        << "</text>";
  }
  for (double z = std::ceil(pz_lo / z_step) * z_step; z <= pz_hi; z += z_step) {
    svg << "<text x=\"" << num(prof_x0 - 44) << "\" y=\"" << num(py(z) + 4) << "\">" << tick_label(z, z_step) << "</text>";
  }
  svg << "</g>\n";
  svg << "<text x=\"" << num(prof_x0 + prof_w / 2) << "\" y=\"" << num(prof_y0 + prof_h + 30)
      << "\">h (m)</text><text x=\"" << num(prof_x0 - 48) << "\" y=\"" << num(prof_y0 - 12) << "\">z (m)</text>\n";
  for (const auto& g : ground) {
    svg << "<polygon class=\"ground\" fill=\"#c8b48c\" stroke=\"#7a6440\" points=\"";
    svg << num(px(g.front().x())) << ',' << num(prof_y0 + prof_h) << ' ';
    for (const Vec2d& v : g) svg << num(px(v.x())) << ',' << num(py(v.y())) << ' ';
    svg << num(px(g.back().x())) << ',' << num(prof_y0 + prof_h) << "\"/>\n";
  }
  draw_path(svg, pts, options, prof_at, "profile");
  // The approach axis a at intervals, drawn in the profile's plane (its component across
  // the plane foreshortens the arrow). With heights exaggerated the arrow is mapped as a
  // normal is, so that it keeps its right angle to the drawn surface.
  if (!pts.empty()) {
    const std::size_t every = options.approach_every > 0
                                  ? options.approach_every
                                  : std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(
                                                                 pts.size() * kArrowSpacingPx / std::max(prof_w, 1.0))));
    svg << "<g id=\"approach\" stroke=\"" << kApproachColour << "\" stroke-width=\"1.5\" data-every=\"" << every
        << "\">";
    for (std::size_t i = 0; i < pts.size(); i += every) {
      const Vec2d t = horizontal_direction(pts, i);
      const double a_h = pts[i].a.head<2>().dot(t), a_z = pts[i].a.z();
      // Picture direction (right, down) of the in-plane part of a.
      Vec2d d(a_h * exaggeration, -a_z);
      const double in_plane = std::hypot(a_h, a_z);
      if (d.norm() > 0) d = d.normalized() * in_plane * kArrowPx;
      const Vec2d tip = prof_at(i), tail = tip - d;
      svg << "<line class=\"approach\" x1=\"" << num(tail.x()) << "\" y1=\"" << num(tail.y()) << "\" x2=\""
          << num(tip.x()) << "\" y2=\"" << num(tip.y()) << "\" marker-end=\"url(#arrowhead)\"/>";
    }
    svg << "</g>\n";
  }
  for (std::size_t i = 0; i < target_prof.size(); ++i) {
    const std::string name = "A" + std::to_string(i + 1);
    const Vec2d at = labels.place(target_prof[i].x(), target_prof[i].y(), 5, name.size(), prof_rect);
    svg << "<g class=\"target-profile\" data-h-m=\"" << target_h[i] << "\"><circle cx=\"" << num(target_prof[i].x())
        << "\" cy=\"" << num(target_prof[i].y()) << "\" r=\"5\" fill=\"white\" stroke=\"black\" "
        << "stroke-width=\"1.5\"/>" << text_label(at, name) << "</g>\n";
  }

  // Legend.
  svg << "<g id=\"legend\">\n";
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double x = kMargin + (i % 2) * (plot_w / 2 + 20), y = legend_y0 + (i / 2) * 20.0;
    const Entry& e = entries[i];
    svg << "<g id=\"" << e.id << "\">";
    if (e.id == "legend-reachable" || e.id == "legend-unreachable" || e.id == "legend-path") {
      const char* c = e.id == "legend-reachable" ? kReachColour : e.id == "legend-unreachable" ? kNoReachColour : kPathColour;
      svg << "<line x1=\"" << num(x) << "\" y1=\"" << num(y - 4) << "\" x2=\"" << num(x + 30) << "\" y2=\""
          << num(y - 4) << "\" stroke=\"" << c << "\" stroke-width=\"3\"/>";
    } else if (e.id == "legend-bridge") {
      svg << "<line x1=\"" << num(x) << "\" y1=\"" << num(y - 4) << "\" x2=\"" << num(x + 30) << "\" y2=\""
          << num(y - 4) << "\" stroke=\"#444\" stroke-width=\"2\" stroke-dasharray=\"6,4\"/>";
    } else if (e.id == "legend-no-surface") {
      svg << "<rect x=\"" << num(x) << "\" y=\"" << num(y - 11) << "\" width=\"30\" height=\"14\" "
          << "fill=\"url(#nosurface)\" stroke=\"#999\"/>";
    } else if (e.id == "legend-target") {
      svg << "<circle cx=\"" << num(x + 15) << "\" cy=\"" << num(y - 4) << "\" r=\"5\" fill=\"white\" "
          << "stroke=\"black\" stroke-width=\"1.5\"/>";
    } else if (e.id == "legend-approach") {
      svg << "<line x1=\"" << num(x + 15) << "\" y1=\"" << num(y - 14) << "\" x2=\"" << num(x + 15) << "\" y2=\""
          << num(y + 2) << "\" stroke=\"" << kApproachColour << "\" stroke-width=\"1.5\" "
          << "marker-end=\"url(#arrowhead)\"/>";
    } else if (e.id == "legend-ground") {
      svg << "<rect x=\"" << num(x) << "\" y=\"" << num(y - 11) << "\" width=\"30\" height=\"14\" "
          << "fill=\"#c8b48c\" stroke=\"#7a6440\"/>";
    }
    svg << "<text x=\"" << num(x + 38) << "\" y=\"" << num(y) << "\">" << escape(e.text) << "</text></g>\n";
  }
  svg << "</g>\n</svg>\n";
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
  view.height_at = [&surface](double x, double y) -> std::optional<double> {
    const auto hit = topmost_hit(surface, x, y);
    if (!hit) return std::nullopt;
    return hit->point.z();
  };
  if (in_view.size() <= options.max_triangles) {
    for (std::uint32_t f : in_view) {
      ShadedPolygon poly;
      for (std::uint32_t v : surface.mesh.faces[f]) {
        poly.xy.push_back(surface.mesh.vertices[v].head<2>());
        poly.z += surface.mesh.vertices[v].z() / 3.0;
      }
      view.polygons.push_back(std::move(poly));
    }
    view.caption = "Mesh: " + std::to_string(surface.mesh.num_faces()) + " triangles, shaded by mean height.";
  } else {
    view.raster = true;
    view.caption = "Mesh: " + std::to_string(surface.mesh.num_faces()) +
                   " triangles, shaded by the height of the topmost surface.";
  }
  return render(trajectory, box, view, options);
}

std::string trajectory_svg(const Trajectory& trajectory, const Plane& plane,
                           const SvgOptions& options) {
  const Box2 box = view_box(trajectory, Box2());
  SurfaceView view;
  // Heights along z exist only where the plane is not vertical.
  if (std::abs(plane.m.z()) > 1e-9) {
    view.raster = true;
    view.height_at = [plane](double x, double y) -> std::optional<double> {
      return (plane.d - plane.m.x() * x - plane.m.y() * y) / plane.m.z();
    };
  }
  std::ostringstream caption;
  caption.precision(4);
  caption << "Plane m = (" << plane.m.x() << ", " << plane.m.y() << ", " << plane.m.z()
          << "), d = " << plane.d << " m, shaded by height.";
  view.caption = caption.str();
  return render(trajectory, box, view, options);
}

std::string trajectory_svg(const Trajectory& trajectory, const SvgOptions& options) {
  SurfaceView view;
  view.caption = "No surface given: the path alone.";
  return render(trajectory, view_box(trajectory, Box2()), view, options);
}

void write_svg(const std::filesystem::path& path, const std::string& svg) {
  write_file_atomic(path, [&](std::ostream& out) { out << svg; }, /*binary=*/true);
}

}  // namespace aimpath::path
