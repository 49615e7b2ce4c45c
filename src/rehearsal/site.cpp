#include "aimpath/rehearsal/site.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::rehearsal {
namespace {

// Entering hit of origin + t·d on a sphere, t in [0, t_max]; nullopt when the origin is
// inside (that case is refused by the caller) or the ray misses.
std::optional<double> sphere_hit(const Rock& rock, const Vec3& o, const Vec3& d, double t_max) {
  const Vec3 oc = o - rock.centre_W;
  const double a = d.squaredNorm();
  const double b = oc.dot(d);
  const double c = oc.squaredNorm() - rock.radius * rock.radius;
  const double disc = b * b - a * c;
  if (disc < 0.0) return std::nullopt;
  const double t = (-b - std::sqrt(disc)) / a;
  if (t < 0.0 || t > t_max) return std::nullopt;
  return t;
}

double rock_top(const Rock& rock, double x, double y) {
  const double r2 = (Eigen::Vector2d(x, y) - rock.centre_W.head<2>()).squaredNorm();
  const double R2 = rock.radius * rock.radius;
  return r2 < R2 ? rock.centre_W.z() + std::sqrt(R2 - r2) : -std::numeric_limits<double>::infinity();
}

bool in_fouling(const WorkSite& site, double x, double y) {
  if (!site.ground.pipe) return false;
  const scene::Pipe& pipe = *site.ground.pipe;
  const double s = (Vec3(x, y, pipe.p_V_axis.z()) - pipe.p_V_axis).dot(pipe.axis_direction());
  for (const FoulingPatch& f : site.fouling)
    if (s >= f.from && s <= f.to) return true;
  return false;
}

}  // namespace

std::optional<scene::SceneHit> intersect(const WorkSite& site, const Vec3& origin_W, const Vec3& direction_W,
                                         double t_max) {
  for (const Rock& rock : site.rocks)
    if ((origin_W - rock.centre_W).norm() < rock.radius) return std::nullopt;
  std::optional<scene::SceneHit> best = scene::intersect(site.ground, origin_W, direction_W, t_max);
  for (const Rock& rock : site.rocks) {
    const auto t = sphere_hit(rock, origin_W, direction_W, best ? best->t : t_max);
    if (!t) continue;
    scene::SceneHit hit;
    hit.t = *t;
    hit.p_V = origin_W + *t * direction_W;
    hit.n_V = (hit.p_V - rock.centre_W).normalized();
    hit.part = scene::SurfacePart::kBottom;
    best = hit;
  }
  return best;
}

double distance_to_surface(const WorkSite& site, const Vec3& p_W) {
  double d = scene::distance_to_surface(site.ground, p_W);
  for (const Rock& rock : site.rocks) d = std::min(d, std::abs((p_W - rock.centre_W).norm() - rock.radius));
  return d;
}

double surface_height(const WorkSite& site, double x, double y) {
  double z = scene::surface_height(site.ground, x, y);
  for (const Rock& rock : site.rocks) z = std::max(z, rock_top(rock, x, y));
  return z;
}

SitePart part_at(const WorkSite& site, double x, double y) {
  const double ground = scene::surface_height(site.ground, x, y);
  for (const Rock& rock : site.rocks)
    if (rock_top(rock, x, y) > ground) return SitePart::kRock;
  if (scene::surface_part(site.ground, x, y) == scene::SurfacePart::kPipe)
    return in_fouling(site, x, y) ? SitePart::kFouling : SitePart::kPipe;
  if (site.sampling) {
    const Eigen::Vector2d d = (Eigen::Vector2d(x, y) - site.sampling->centre).cwiseAbs();
    if (d.x() <= site.sampling->size.x() / 2 && d.y() <= site.sampling->size.y() / 2) return SitePart::kSamplingArea;
  }
  return SitePart::kBottom;
}

TriangleMesh site_mesh(const WorkSite& site, double x_min, double x_max, double y_min, double y_max,
                       double spacing) {
  if (!(x_max > x_min) || !(y_max > y_min) || !(spacing > 0.0) || !std::isfinite(spacing))
    throw InputError("site mesh: the region must not be empty and the spacing must be > 0");
  const auto nx = static_cast<std::size_t>(std::ceil((x_max - x_min) / spacing)) + 1;
  const auto ny = static_cast<std::size_t>(std::ceil((y_max - y_min) / spacing)) + 1;
  if (nx * ny > 4'000'000) throw InputError("site mesh: more than 4e6 vertices (spacing too small)");
  TriangleMesh mesh;
  mesh.vertices.reserve(nx * ny);
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i) {
      const double x = std::min(x_min + static_cast<double>(i) * spacing, x_max);
      const double y = std::min(y_min + static_cast<double>(j) * spacing, y_max);
      mesh.vertices.emplace_back(x, y, surface_height(site, x, y));
    }
  const auto at = [nx](std::size_t i, std::size_t j) { return static_cast<std::uint32_t>(j * nx + i); };
  for (std::size_t j = 0; j + 1 < ny; ++j)
    for (std::size_t i = 0; i + 1 < nx; ++i) {
      mesh.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return mesh;
}

std::vector<sim::SceneryGeom> site_geoms(const WorkSite& site, double x_min, double x_max, double y_min,
                                         double y_max) {
  using Type = sim::SceneryGeom::Type;
  std::vector<sim::SceneryGeom> geoms;
  const Eigen::Vector2d centre((x_min + x_max) / 2, (y_min + y_max) / 2);
  const Eigen::Vector2d half((x_max - x_min) / 2, (y_max - y_min) / 2);
  sim::SceneryGeom bottom;
  bottom.name = "seabed";
  bottom.type = Type::kPlane;
  bottom.X_WG.translation() = Vec3(centre.x(), centre.y(), scene::bottom_height(site.ground, centre.x(), centre.y()));
  bottom.size = Vec3(half.x(), half.y(), 0.1);
  bottom.rgba = {0.76f, 0.70f, 0.50f, 1.0f};
  geoms.push_back(bottom);
  if (site.ground.pipe) {
    const scene::Pipe& pipe = *site.ground.pipe;
    const Vec3 axis = pipe.axis_direction();
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis);
    const double half_length = half.norm();
    auto cylinder = [&](const std::string& name, double from, double to, double radius,
                        std::array<float, 4> rgba) {
      sim::SceneryGeom g;
      g.name = name;
      g.type = Type::kCylinder;
      g.X_WG.linear() = q.toRotationMatrix();
      g.X_WG.translation() = pipe.p_V_axis + axis * ((from + to) / 2);
      g.size = Vec3(radius, (to - from) / 2, 0.0);
      g.rgba = rgba;
      geoms.push_back(g);
    };
    cylinder("pipeline", -half_length, half_length, pipe.radius, {0.35f, 0.35f, 0.38f, 1.0f});
    for (std::size_t k = 0; k < site.fouling.size(); ++k)
      cylinder("fouling_" + std::to_string(k), site.fouling[k].from, site.fouling[k].to, pipe.radius * 1.05,
               {0.30f, 0.55f, 0.20f, 1.0f});
  }
  for (std::size_t k = 0; k < site.rocks.size(); ++k) {
    sim::SceneryGeom g;
    g.name = "rock_" + std::to_string(k);
    g.type = Type::kSphere;
    g.X_WG.translation() = site.rocks[k].centre_W;
    g.size = Vec3(site.rocks[k].radius, 0.0, 0.0);
    g.rgba = {0.45f, 0.42f, 0.40f, 1.0f};
    geoms.push_back(g);
  }
  if (site.sampling) {
    sim::SceneryGeom g;
    g.name = "sampling_area";
    g.type = Type::kBox;
    const Eigen::Vector2d c = site.sampling->centre;
    g.X_WG.translation() = Vec3(c.x(), c.y(), scene::bottom_height(site.ground, c.x(), c.y()));
    g.size = Vec3(site.sampling->size.x() / 2, site.sampling->size.y() / 2, 0.005);
    g.rgba = {0.90f, 0.80f, 0.30f, 0.6f};
    geoms.push_back(g);
  }
  return geoms;
}

}  // namespace aimpath::rehearsal
