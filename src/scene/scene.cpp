#include "aimpath/scene/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace aimpath::scene {
namespace {

// Marching steps never shrink below this: a feature thinner than 0.1 mm along the ray
// could be stepped over, far below the sonar's 5 mm range noise.
constexpr double kMinStep = 1e-4;
// Bisection stops at this bracket width relative to max(1, t): ~1e-13 m at sonar ranges.
constexpr double kBisectTolerance = 1e-13;
constexpr double kFarClamp = 1000.0;

double wave_sum(const std::vector<Wave>& waves, const Eigen::Vector2d& q) {
  double sum = 0.0;
  for (const Wave& w : waves) sum += w.amplitude * std::sin(w.k.dot(q) + w.phase);
  return sum;
}

Eigen::Vector2d wave_gradient(const std::vector<Wave>& waves, const Eigen::Vector2d& q) {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (const Wave& w : waves) g += w.amplitude * std::cos(w.k.dot(q) + w.phase) * w.k;
  return g;
}

double wave_slope_bound(const std::vector<Wave>& waves) {
  double b = 0.0;
  for (const Wave& w : waves) b += std::abs(w.amplitude) * w.k.norm();
  return b;
}

double wave_amplitude_bound(const std::vector<Wave>& waves) {
  double b = 0.0;
  for (const Wave& w : waves) b += std::abs(w.amplitude);
  return b;
}

// Signed lateral offset of (x, y) from the pipe axis, in the horizontal plane.
double pipe_lateral(const Pipe& pipe, double x, double y) {
  const Eigen::Vector2d normal_h(-std::sin(pipe.heading), std::cos(pipe.heading));
  return (Eigen::Vector2d(x, y) - pipe.p_V_axis.head<2>()).dot(normal_h);
}

std::optional<double> pipe_top(const Pipe& pipe, double x, double y) {
  const double s = pipe_lateral(pipe, x, y);
  if (std::abs(s) > pipe.radius) return std::nullopt;
  return pipe.p_V_axis.z() + std::sqrt(pipe.radius * pipe.radius - s * s);
}

// Component of v orthogonal to the pipe axis.
Vec3 radial_part(const Pipe& pipe, const Vec3& v) {
  const Vec3 u = pipe.axis_direction();
  return v - v.dot(u) * u;
}

// Entering hit of a ray (unit direction) on the cylinder, t >= 0.
std::optional<double> intersect_pipe(const Pipe& pipe, const Vec3& origin, const Vec3& dir) {
  const Vec3 o = radial_part(pipe, origin - pipe.p_V_axis);
  const Vec3 d = radial_part(pipe, dir);
  const double a = d.squaredNorm();
  const double b = 2.0 * o.dot(d);
  const double c = o.squaredNorm() - pipe.radius * pipe.radius;
  if (c <= 0.0 || a <= 0.0) return std::nullopt;  // inside, or parallel to the axis
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return std::nullopt;
  // Stable roots: q = −(b + sign(b)·√disc) / 2, roots q/a and c/q.
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  if (q == 0.0) return std::nullopt;
  const double t = std::min(q / a, c / q);
  if (t < 0.0) return std::nullopt;  // c > 0: both roots behind the origin
  return t;
}

// First crossing of the bottom along a unit-direction ray within [0, t_end].
std::optional<double> intersect_bottom(const Scene& scene, const Vec3& origin,
                                       const Vec3& dir, double t_end) {
  auto f = [&](double t) {
    const Vec3 p = origin + t * dir;
    return p.z() - bottom_height(scene, p.x(), p.y());
  };
  // |df/dt| <= |d_z| + |∇h|·|d_xy|: a step of f / rate cannot pass the surface.
  const double rate = std::abs(dir.z()) + bottom_slope_bound(scene) * dir.head<2>().norm();
  double t = 0.0;
  double ft = f(t);
  if (!(ft > 0.0)) return std::nullopt;
  while (t < t_end) {
    double step = rate > 0.0 ? std::max(ft / rate, kMinStep) : t_end - t;
    const double t_next = std::min(t + step, t_end);
    const double f_next = f(t_next);
    if (f_next <= 0.0) {
      double lo = t, hi = t_next;
      for (int i = 0; i < 200 && hi - lo > kBisectTolerance * std::max(1.0, hi); ++i) {
        const double mid = 0.5 * (lo + hi);
        (f(mid) > 0.0 ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    }
    t = t_next;
    ft = f_next;
  }
  return std::nullopt;
}

}  // namespace

Vec3 Pipe::axis_direction() const { return Vec3(std::cos(heading), std::sin(heading), 0.0); }

Scene default_scene(std::uint64_t seed) {
  using std::numbers::pi;
  Scene scene;
  scene.z0 = -1.5;
  scene.slope = Eigen::Vector2d(0.03, -0.02);
  scene.waves = {
      Wave{0.03, Eigen::Vector2d(2 * pi / 3.0, 2 * pi / 7.0), 0.4},
      Wave{0.02, Eigen::Vector2d(-2 * pi / 5.0, 2 * pi / 2.5), 1.3},
  };
  RoughPatch rough;
  rough.centre = Eigen::Vector2d(1.7, -0.5);
  rough.radius = 0.45;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 4; ++i) {
    const double amplitude = 0.01 + 0.015 * unit(rng);
    const double wavelength = 0.15 + 0.25 * unit(rng);
    const double direction = 2 * pi * unit(rng);
    const double phase = 2 * pi * unit(rng);
    rough.waves.push_back(Wave{amplitude,
                               (2 * pi / wavelength) *
                                   Eigen::Vector2d(std::cos(direction), std::sin(direction)),
                               phase});
  }
  scene.rough = rough;
  Pipe pipe;
  pipe.heading = pi / 2;
  pipe.radius = 0.15;
  constexpr double kEmbedment = 0.02;  // the pipe has settled 2 cm into the sediment
  pipe.p_V_axis = Vec3(1.0, 0.0, bottom_height(scene, 1.0, 0.0) + pipe.radius - kEmbedment);
  scene.pipe = pipe;
  return scene;
}

double bottom_height(const Scene& scene, double x, double y) {
  const Eigen::Vector2d q(x, y);
  double h = scene.z0 + scene.slope.dot(q) + wave_sum(scene.waves, q);
  if (scene.rough) {
    const RoughPatch& r = *scene.rough;
    const double rho = (q - r.centre).norm();
    if (rho < r.radius) {
      const double window = 0.5 * (1.0 + std::cos(std::numbers::pi * rho / r.radius));
      h += window * wave_sum(r.waves, q);
    }
  }
  return h;
}

Eigen::Vector2d bottom_gradient(const Scene& scene, double x, double y) {
  const Eigen::Vector2d q(x, y);
  Eigen::Vector2d g = scene.slope + wave_gradient(scene.waves, q);
  if (scene.rough) {
    const RoughPatch& r = *scene.rough;
    const Eigen::Vector2d offset = q - r.centre;
    const double rho = offset.norm();
    if (rho < r.radius) {
      const double arg = std::numbers::pi * rho / r.radius;
      const double window = 0.5 * (1.0 + std::cos(arg));
      g += window * wave_gradient(r.waves, q);
      if (rho > 0.0) {
        const double dwindow = -0.5 * std::numbers::pi / r.radius * std::sin(arg);
        g += dwindow * wave_sum(r.waves, q) * offset / rho;
      }
    }
  }
  return g;
}

double bottom_slope_bound(const Scene& scene) {
  double bound = scene.slope.norm() + wave_slope_bound(scene.waves);
  if (scene.rough && scene.rough->radius > 0.0) {
    // |∇(w g)| <= |∇w| |g| + |w| |∇g| with |w| <= 1, |∇w| <= π / (2 radius).
    bound += std::numbers::pi / (2.0 * scene.rough->radius) *
                 wave_amplitude_bound(scene.rough->waves) +
             wave_slope_bound(scene.rough->waves);
  }
  return bound;
}

double surface_height(const Scene& scene, double x, double y) {
  const double h = bottom_height(scene, x, y);
  if (!scene.pipe) return h;
  const auto top = pipe_top(*scene.pipe, x, y);
  return top ? std::max(h, *top) : h;
}

SurfacePart surface_part(const Scene& scene, double x, double y) {
  if (scene.pipe) {
    const auto top = pipe_top(*scene.pipe, x, y);
    if (top && *top > bottom_height(scene, x, y)) return SurfacePart::kPipe;
  }
  return SurfacePart::kBottom;
}

Vec3 surface_normal(const Scene& scene, double x, double y) {
  if (surface_part(scene, x, y) == SurfacePart::kPipe) {
    const Pipe& pipe = *scene.pipe;
    const Vec3 p(x, y, *pipe_top(pipe, x, y));
    return radial_part(pipe, p - pipe.p_V_axis).normalized();
  }
  const Eigen::Vector2d g = bottom_gradient(scene, x, y);
  return Vec3(-g.x(), -g.y(), 1.0).normalized();
}

std::optional<SceneHit> intersect(const Scene& scene, const Vec3& origin,
                                  const Vec3& direction, double t_max) {
  const double scale = direction.norm();
  if (!(scale > 0.0) || !std::isfinite(scale) || !origin.allFinite() || std::isnan(t_max))
    return std::nullopt;
  const Vec3 dir = direction / scale;
  double t_end = std::min(t_max, kFarClamp) * scale;
  if (t_end < 0.0) return std::nullopt;
  if (!(origin.z() > bottom_height(scene, origin.x(), origin.y()))) return std::nullopt;
  if (scene.pipe &&
      radial_part(*scene.pipe, origin - scene.pipe->p_V_axis).norm() <= scene.pipe->radius)
    return std::nullopt;

  std::optional<double> t_pipe;
  if (scene.pipe) {
    t_pipe = intersect_pipe(*scene.pipe, origin, dir);
    if (t_pipe && *t_pipe > t_end) t_pipe.reset();
  }
  // A pipe hit below the bottom is beyond a bottom crossing, so searching the bottom only
  // up to the pipe hit settles which comes first.
  const auto t_bottom = intersect_bottom(scene, origin, dir, t_pipe ? *t_pipe : t_end);
  SceneHit hit;
  if (t_bottom) {
    hit.t = *t_bottom;
    hit.p_V = origin + hit.t * dir;
    const Eigen::Vector2d g = bottom_gradient(scene, hit.p_V.x(), hit.p_V.y());
    hit.n_V = Vec3(-g.x(), -g.y(), 1.0).normalized();
    hit.part = SurfacePart::kBottom;
  } else if (t_pipe) {
    hit.t = *t_pipe;
    hit.p_V = origin + hit.t * dir;
    hit.n_V = radial_part(*scene.pipe, hit.p_V - scene.pipe->p_V_axis).normalized();
    hit.part = SurfacePart::kPipe;
  } else {
    return std::nullopt;
  }
  hit.t /= scale;
  return hit;
}

double distance_to_surface(const Scene& scene, const Vec3& p_V) {
  const Eigen::Vector2d g = bottom_gradient(scene, p_V.x(), p_V.y());
  double d = std::abs(p_V.z() - bottom_height(scene, p_V.x(), p_V.y())) /
             std::sqrt(1.0 + g.squaredNorm());
  if (scene.pipe) {
    const double to_axis = radial_part(*scene.pipe, p_V - scene.pipe->p_V_axis).norm();
    d = std::min(d, std::abs(to_axis - scene.pipe->radius));
  }
  return d;
}

}  // namespace aimpath::scene
