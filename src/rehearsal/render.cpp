#include "aimpath/rehearsal/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "aimpath/core/error.hpp"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb_image_write.h>

namespace aimpath::rehearsal {
namespace {

using Rgb = std::array<std::uint8_t, 3>;
constexpr Rgb kWater{12, 34, 56};

Vec3 part_colour(SitePart part) {
  switch (part) {
    case SitePart::kBottom: return {0.76, 0.70, 0.50};
    case SitePart::kPipe: return {0.55, 0.55, 0.60};
    case SitePart::kFouling: return {0.30, 0.60, 0.22};
    case SitePart::kRock: return {0.50, 0.46, 0.44};
    case SitePart::kSamplingArea: return {0.92, 0.78, 0.30};
  }
  return {1, 0, 1};
}

Rgb to_rgb(const Vec3& c) {
  Rgb out;
  for (int i = 0; i < 3; ++i) out[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(std::clamp(c[i], 0.0, 1.0) * 255.0 + 0.5);
  return out;
}

// Inside the pipe's cylinder or a rock's sphere.
bool inside_solid(const WorkSite& site, const Vec3& p) {
  if (site.ground.pipe) {
    const scene::Pipe& pipe = *site.ground.pipe;
    if ((p - pipe.p_V_axis).cross(pipe.axis_direction()).norm() <= pipe.radius) return true;
  }
  for (const Rock& rock : site.rocks)
    if ((p - rock.centre_W).norm() <= rock.radius) return true;
  return false;
}

struct Axes {
  Vec3 forward, right, up;
};
Axes axes(const CameraView& c) {
  Axes a;
  a.forward = c.forward_W.normalized();
  Vec3 right = a.forward.cross(Vec3::UnitZ());
  if (right.norm() < 1e-9) right = Vec3::UnitY().cross(a.forward) * -1.0;  // looking straight down
  a.right = right.normalized();
  a.up = a.right.cross(a.forward);
  return a;
}

void write_to_vector(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(context);
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  out->insert(out->end(), bytes, bytes + size);
}

}  // namespace

Image::Image(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0) {}

void Image::set(int x, int y, const Rgb& c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  rgb[i] = c[0];
  rgb[i + 1] = c[1];
  rgb[i + 2] = c[2];
}

std::optional<Eigen::Vector2d> project(const CameraView& c, const Vec3& p_W) {
  const Axes a = axes(c);
  const Vec3 d = p_W - c.p_W;
  const double z = d.dot(a.forward);
  if (z <= 1e-9) return std::nullopt;
  const double f = (c.width / 2.0) / std::tan(c.hfov_deg * std::numbers::pi / 360.0);
  return Eigen::Vector2d(c.width / 2.0 + f * d.dot(a.right) / z, c.height / 2.0 - f * d.dot(a.up) / z);
}

Image render_camera(const raycast::Bvh& bvh, const TriangleMesh& mesh, const WorkSite& site, const CameraView& c) {
  Image image(c.width, c.height);
  const Axes a = axes(c);
  const double f = (c.width / 2.0) / std::tan(c.hfov_deg * std::numbers::pi / 360.0);
  std::vector<raycast::Ray> rays;
  rays.reserve(static_cast<std::size_t>(c.width * c.height));
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      raycast::Ray ray;
      ray.origin = c.p_W;
      ray.direction = (a.forward * f + a.right * (x + 0.5 - c.width / 2.0) - a.up * (y + 0.5 - c.height / 2.0)).normalized();
      ray.t_max = 50.0;
      rays.push_back(ray);
    }
  std::vector<std::optional<raycast::Hit>> hits(rays.size());
  bvh.first_hits(rays, hits, 1);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const int x = static_cast<int>(i % static_cast<std::size_t>(c.width)), y = static_cast<int>(i / static_cast<std::size_t>(c.width));
    if (!hits[i]) {
      image.set(x, y, kWater);
      continue;
    }
    const Face& face = mesh.faces[hits[i]->triangle];
    const Vec3 n = (mesh.vertices[face[1]] - mesh.vertices[face[0]]).cross(mesh.vertices[face[2]] - mesh.vertices[face[0]]).normalized();
    const double facing = std::abs(n.dot(rays[i].direction));
    // Light falls off in water with distance: a blue-green haze over a few metres.
    const double haze = 1.0 - std::exp(-hits[i]->t / 6.0);
    const Vec3 base = part_colour(part_at(site, hits[i]->point.x(), hits[i]->point.y())) * (0.35 + 0.65 * facing);
    image.set(x, y, to_rgb(base * (1.0 - haze) + Vec3(kWater[0], kWater[1], kWater[2]) / 255.0 * haze));
  }
  return image;
}

Eigen::Vector2d top_pixel(const ViewRegion& r, double s, const Vec3& p) {
  return {(p.x() - r.x_min) * s, (r.y_max - p.y()) * s};
}
Eigen::Vector2d side_pixel(const ViewRegion& r, double s, const Vec3& p) {
  return {(p.x() - r.x_min) * s, (r.z_max - p.z()) * s};
}

Image render_top(const WorkSite& site, const ViewRegion& r, double s) {
  const int w = std::max(1, static_cast<int>(std::lround((r.x_max - r.x_min) * s)));
  const int h = std::max(1, static_cast<int>(std::lround((r.y_max - r.y_min) * s)));
  Image image(w, h);
  double z_lo = 1e9, z_hi = -1e9;
  std::vector<double> z(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double px = r.x_min + (x + 0.5) / s, py = r.y_max - (y + 0.5) / s;
      z[static_cast<std::size_t>(y * w + x)] = surface_height(site, px, py);
      z_lo = std::min(z_lo, z[static_cast<std::size_t>(y * w + x)]);
      z_hi = std::max(z_hi, z[static_cast<std::size_t>(y * w + x)]);
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double px = r.x_min + (x + 0.5) / s, py = r.y_max - (y + 0.5) / s;
      const double shade = z_hi > z_lo ? (z[static_cast<std::size_t>(y * w + x)] - z_lo) / (z_hi - z_lo) : 0.5;
      image.set(x, y, to_rgb(part_colour(part_at(site, px, py)) * (0.55 + 0.45 * shade)));
    }
  return image;
}

Image render_side(const WorkSite& site, const ViewRegion& r, double section_y, double s) {
  const int w = std::max(1, static_cast<int>(std::lround((r.x_max - r.x_min) * s)));
  const int h = std::max(1, static_cast<int>(std::lround((r.z_max - r.z_min) * s)));
  Image image(w, h);
  for (int x = 0; x < w; ++x) {
    const double px = r.x_min + (x + 0.5) / s;
    const double top = surface_height(site, px, section_y);
    const double ground = scene::bottom_height(site.ground, px, section_y);
    const Vec3 colour = part_colour(part_at(site, px, section_y));
    const Vec3 sand = part_colour(SitePart::kBottom);
    for (int y = 0; y < h; ++y) {
      const double pz = r.z_max - (y + 0.5) / s;
      // Above the top: water; between the bottom and the top: the pipe or the rock there;
      // below the bottom: sediment, darker with depth.
      if (pz > top)
        image.set(x, y, kWater);
      else if (pz > ground)
        image.set(x, y, inside_solid(site, Vec3(px, section_y, pz)) ? to_rgb(colour) : kWater);
      else
        image.set(x, y, to_rgb(sand * (pz > ground - 0.02 ? 1.0 : 0.6)));
    }
  }
  return image;
}

void draw_polyline(Image& image, const std::vector<Eigen::Vector2d>& points, const Rgb& colour, int thickness) {
  const int half = std::max(0, thickness / 2);
  auto dot = [&](double x, double y) {
    const int cx = static_cast<int>(std::floor(x)), cy = static_cast<int>(std::floor(y));
    for (int dy = -half; dy <= half; ++dy)
      for (int dx = -half; dx <= half; ++dx) image.set(cx + dx, cy + dy, colour);
  };
  for (std::size_t i = 1; i < points.size(); ++i) {
    const Eigen::Vector2d a = points[i - 1], b = points[i];
    if (!a.allFinite() || !b.allFinite()) continue;
    const double length = (b - a).norm();
    if (length > 4.0 * (image.width + image.height)) continue;  // far off the picture
    const int steps = std::max(1, static_cast<int>(std::ceil(length * 2.0)));
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / steps);
      dot(p.x(), p.y());
    }
  }
}

std::vector<std::uint8_t> encode_png(const Image& image) {
  std::vector<std::uint8_t> out;
  if (image.width <= 0 || image.height <= 0 ||
      stbi_write_png_to_func(write_to_vector, &out, image.width, image.height, 3, image.rgb.data(), image.width * 3) == 0)
    throw ProcessingError("png: cannot encode a " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                          " picture");
  return out;
}

std::string svg_plot(const std::string& title, const std::string& y_label, const std::vector<double>& t,
                     const std::vector<PlotSeries>& series, const std::vector<PlotBand>& bands) {
  constexpr double W = 760, H = 300, L = 70, R = 150, T = 34, B = 42;
  double t0 = t.empty() ? 0.0 : t.front(), t1 = t.empty() ? 1.0 : t.back();
  if (!(t1 > t0)) t1 = t0 + 1.0;
  double lo = 0.0, hi = 0.0;
  bool any = false;
  for (const PlotSeries& s : series)
    for (double v : s.values)
      if (std::isfinite(v)) {
        lo = any ? std::min(lo, v) : v;
        hi = any ? std::max(hi, v) : v;
        any = true;
      }
  lo = std::min(lo, 0.0);
  if (!(hi > lo)) hi = lo + 1.0;
  hi += 0.05 * (hi - lo);
  const auto X = [&](double v) { return L + (v - t0) / (t1 - t0) * (W - L - R); };
  const auto Y = [&](double v) { return H - B - (v - lo) / (hi - lo) * (H - T - B); };
  const auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return std::string(buf);
  };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << L << "\" y=\"20\" font-size=\"14\">" << title << "</text>\n"
    << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\"" << H - T - B
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  constexpr double kCharWidth = 6.5;  // px of an 11 px sans-serif character, about
  for (const PlotBand& b : bands) {
    const double x0 = X(std::clamp(b.t0, t0, t1)), x1 = X(std::clamp(b.t1, t0, t1));
    if (!(x1 > x0)) continue;
    o << "<rect class=\"phase\" x=\"" << num(x0) << "\" y=\"" << T << "\" width=\"" << num(x1 - x0) << "\" height=\""
      << H - T - B << "\" fill=\"" << b.colour << "\"><title>" << b.name << " " << num(b.t0) << "-" << num(b.t1)
      << " s</title></rect>\n";
    if (x1 - x0 >= kCharWidth * static_cast<double>(b.name.size()) + 4)
      o << "<text x=\"" << num(0.5 * (x0 + x1)) << "\" y=\"" << T + 12 << "\" font-size=\"11\" fill=\"#555\" "
        << "text-anchor=\"middle\">" << b.name << "</text>\n";
  }
  for (int k = 0; k <= 5; ++k) {
    const double tv = t0 + (t1 - t0) * k / 5.0, yv = lo + (hi - lo) * k / 5.0;
    o << "<text x=\"" << X(tv) << "\" y=\"" << H - B + 16 << "\" text-anchor=\"middle\">" << num(tv) << "</text>\n"
      << "<line x1=\"" << L << "\" x2=\"" << W - R << "\" y1=\"" << Y(yv) << "\" y2=\"" << Y(yv) << "\" stroke=\"#ddd\"/>\n"
      << "<text x=\"" << L - 6 << "\" y=\"" << Y(yv) + 4 << "\" text-anchor=\"end\">" << num(yv) << "</text>\n";
  }
  o << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 6 << "\" text-anchor=\"middle\">t [s]</text>\n"
    << "<text x=\"14\" y=\"" << (T + H - B) / 2 << "\" transform=\"rotate(-90 14 " << (T + H - B) / 2
    << ")\" text-anchor=\"middle\">" << y_label << "</text>\n";
  for (std::size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    o << "<polyline fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\"1.2\" points=\"";
    const std::size_t n = std::min(s.values.size(), t.size());
    // At most ~2000 vertices per curve: every k-th sample.
    const std::size_t stride = std::max<std::size_t>(1, n / 2000);
    for (std::size_t i = 0; i < n; i += stride)
      if (std::isfinite(s.values[i])) o << num(X(t[i])) << "," << num(Y(s.values[i])) << " ";
    o << "\"/>\n"
      << "<line x1=\"" << W - R + 10 << "\" x2=\"" << W - R + 30 << "\" y1=\"" << T + 10 + 18 * k << "\" y2=\""
      << T + 10 + 18 * k << "\" stroke=\"" << s.colour << "\" stroke-width=\"2\"/>\n"
      << "<text x=\"" << W - R + 34 << "\" y=\"" << T + 14 + 18 * k << "\">" << s.name << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace aimpath::rehearsal
