#include "aimpath/scene/sampling.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::scene {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr std::size_t kMaxPoints = 10'000'000;
// A rotation whose columns are this far from orthonormal is not a pose.
constexpr double kRotationTolerance = 1e-6;

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw InputError(field + ": " + what);
}

void require_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, "must be finite, got " + std::to_string(v));
}

void validate(const SonarSpec& s) {
  if (s.beams < 1) fail("SonarSpec.beams", "must be >= 1, got 0");
  if (s.pings < 1) fail("SonarSpec.pings", "must be >= 1, got 0");
  if (s.beams * s.pings > kMaxPoints) fail("SonarSpec.beams", "beams × pings exceeds 10^7");
  require_finite("SonarSpec.fan_deg", s.fan_deg);
  if (s.fan_deg < 0.0 || s.fan_deg >= 180.0)
    fail("SonarSpec.fan_deg", "must be in [0, 180), got " + std::to_string(s.fan_deg));
  for (const auto& [name, v] : {std::pair{"SonarSpec.tilt_min_deg", s.tilt_min_deg},
                                std::pair{"SonarSpec.tilt_max_deg", s.tilt_max_deg}}) {
    require_finite(name, v);
    if (std::abs(v) >= 90.0) fail(name, "must be in (-90, 90), got " + std::to_string(v));
  }
  require_finite("SonarSpec.max_range", s.max_range);
  if (s.max_range <= 0.0)
    fail("SonarSpec.max_range", "must be > 0, got " + std::to_string(s.max_range));
  require_finite("SonarSpec.range_noise", s.range_noise);
  if (s.range_noise < 0.0)
    fail("SonarSpec.range_noise", "must be >= 0, got " + std::to_string(s.range_noise));
  if (!(s.outlier_fraction >= 0.0 && s.outlier_fraction <= 1.0))
    fail("SonarSpec.outlier_fraction",
         "must be in [0, 1], got " + std::to_string(s.outlier_fraction));
  const Mat3 R = s.X_VS.linear();
  if (!s.X_VS.matrix().allFinite() ||
      !(R.transpose() * R).isApprox(Mat3::Identity(), kRotationTolerance) ||
      R.determinant() < 0.0)
    fail("SonarSpec.X_VS", "rotation is not a proper orthonormal matrix");
}

void validate(const GridSampling& s) {
  require_finite("GridSampling.spacing", s.spacing);
  if (s.spacing <= 0.0)
    fail("GridSampling.spacing", "must be > 0, got " + std::to_string(s.spacing));
  require_finite("GridSampling.noise", s.noise);
  if (s.noise < 0.0) fail("GridSampling.noise", "must be >= 0, got " + std::to_string(s.noise));
  if (!(s.outlier_fraction >= 0.0 && s.outlier_fraction <= 1.0))
    fail("GridSampling.outlier_fraction",
         "must be in [0, 1], got " + std::to_string(s.outlier_fraction));
  const Region& r = s.region;
  for (double v : {r.x_min, r.x_max, r.y_min, r.y_max}) require_finite("GridSampling.region", v);
  if (!(r.x_max > r.x_min) || !(r.y_max > r.y_min))
    fail("GridSampling.region", "must have x_max > x_min and y_max > y_min");
  const double cells = std::ceil((r.x_max - r.x_min) / s.spacing) *
                       std::ceil((r.y_max - r.y_min) / s.spacing);
  if (cells > static_cast<double>(kMaxPoints))
    fail("GridSampling.spacing", "region / spacing gives more than 10^7 points");
  if (s.hole) {
    require_finite("GridSampling.hole", s.hole->radius);
    if (!s.hole->centre.allFinite() || s.hole->radius < 0.0)
      fail("GridSampling.hole", "needs a finite centre and a radius >= 0");
  }
}

}  // namespace

LabelledCloud scan_multibeam_labelled(const Scene& scene, const SonarSpec& spec) {
  validate(spec);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  LabelledCloud out;
  out.cloud.width = spec.beams;
  out.cloud.height = spec.pings;
  out.cloud.points.reserve(spec.beams * spec.pings);
  out.part.reserve(spec.beams * spec.pings);
  const Vec3 o_V = spec.X_VS.translation();
  const Mat3 R_VS = spec.X_VS.linear();
  for (std::size_t ping = 0; ping < spec.pings; ++ping) {
    const double beta =
        kDegToRad * (spec.pings == 1 ? spec.tilt_min_deg
                                     : spec.tilt_min_deg + (spec.tilt_max_deg - spec.tilt_min_deg) *
                                                               static_cast<double>(ping) /
                                                               static_cast<double>(spec.pings - 1));
    for (std::size_t beam = 0; beam < spec.beams; ++beam) {
      const double alpha =
          kDegToRad * (spec.beams == 1 ? 0.0
                                       : spec.fan_deg * (static_cast<double>(beam) /
                                                             static_cast<double>(spec.beams - 1) -
                                                         0.5));
      const Vec3 d_S(std::cos(alpha) * std::sin(beta), std::sin(alpha),
                     -std::cos(alpha) * std::cos(beta));
      const Vec3 d_V = R_VS * d_S;
      // Every beam draws the same three numbers, so one beam's outcome never shifts the
      // random sequence of the next.
      const double n = noise(rng);
      const bool outlier = unit(rng) < spec.outlier_fraction;
      const double u = unit(rng);
      const auto hit = intersect(scene, o_V, d_V, spec.max_range);
      double range = nan;
      SurfacePart part = SurfacePart::kNone;
      if (hit) {
        if (outlier) {
          range = hit->t * (0.25 + 0.7 * u);
          part = SurfacePart::kOutlier;
        } else {
          range = hit->t + spec.range_noise * n;
          part = hit->part;
        }
        if (!(range > 0.0 && range <= spec.max_range)) {
          range = nan;
          part = SurfacePart::kNone;
        }
      }
      out.cloud.points.push_back(std::isnan(range) ? Vec3::Constant(nan) : Vec3(o_V + range * d_V));
      out.part.push_back(part);
    }
  }
  return out;
}

PointCloud scan_multibeam(const Scene& scene, const SonarSpec& spec) {
  return scan_multibeam_labelled(scene, spec).cloud;
}

LabelledCloud sample_unorganized_labelled(const Scene& scene, const GridSampling& spec) {
  validate(spec);
  const Region& r = spec.region;
  const auto nx = static_cast<std::size_t>(std::max(1.0, std::round((r.x_max - r.x_min) / spec.spacing)));
  const auto ny = static_cast<std::size_t>(std::max(1.0, std::round((r.y_max - r.y_min) / spec.spacing)));
  const double cell_x = (r.x_max - r.x_min) / static_cast<double>(nx);
  const double cell_y = (r.y_max - r.y_min) / static_cast<double>(ny);
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  LabelledCloud out;
  out.cloud.points.reserve(nx * ny);
  out.part.reserve(nx * ny);
  for (std::size_t j = 0; j < ny; ++j) {
    for (std::size_t i = 0; i < nx; ++i) {
      const double x = r.x_min + (static_cast<double>(i) + unit(rng)) * cell_x;
      const double y = r.y_min + (static_cast<double>(j) + unit(rng)) * cell_y;
      const double n = noise(rng);
      const bool outlier = unit(rng) < spec.outlier_fraction;
      const double u = unit(rng);
      if (spec.hole && (Eigen::Vector2d(x, y) - spec.hole->centre).norm() < spec.hole->radius)
        continue;
      double z = surface_height(scene, x, y);
      SurfacePart part = surface_part(scene, x, y);
      if (outlier) {
        z += (u < 0.5 ? -1.0 : 1.0) * (0.1 + 0.8 * std::abs(u - 0.5));
        part = SurfacePart::kOutlier;
      } else {
        z += spec.noise * n;
      }
      out.cloud.points.emplace_back(x, y, z);
      out.part.push_back(part);
    }
  }
  out.cloud.width = out.cloud.points.size();
  out.cloud.height = 1;
  return out;
}

PointCloud sample_unorganized(const Scene& scene, const GridSampling& spec) {
  return sample_unorganized_labelled(scene, spec).cloud;
}

}  // namespace aimpath::scene
