#include "aimpath/rehearsal/sensors.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::rehearsal {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180.0;
}  // namespace

double Noise::uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Noise::gaussian() {
  const double u1 = 1.0 - uniform();  // (0, 1]
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

Vec3 sonar_beam_S(double alpha, double beta) {
  return {std::cos(alpha) * std::sin(beta), std::sin(alpha), -std::cos(alpha) * std::cos(beta)};
}

SonarPing ping_sonar(const WorkSite& site, const SonarSettings& s, const Iso3& X_WV_true, std::size_t row, double t,
                     const Iso3& X_WV_nav, Noise& noise, double extra_dropout) {
  if (row >= s.pings)
    throw InputError("sonar: ping row " + std::to_string(row) + " of " + std::to_string(s.pings));
  SonarPing ping;
  ping.row = row;
  ping.t = t;
  ping.X_WV_nav = X_WV_nav;
  ping.p_V.assign(s.beams, Vec3::Constant(kNaN));
  const double beta = (s.tilt_min_deg + (s.tilt_max_deg - s.tilt_min_deg) * static_cast<double>(row) /
                                            static_cast<double>(s.pings - 1)) * kDeg;
  const Iso3 X_WS = X_WV_true * s.X_VS;
  const double lost = std::clamp(s.dropout + extra_dropout, 0.0, 1.0);
  for (std::size_t b = 0; b < s.beams; ++b) {
    const double alpha = (-s.fan_deg / 2 + s.fan_deg * static_cast<double>(b) / static_cast<double>(s.beams - 1)) * kDeg;
    const Vec3 d_S = sonar_beam_S(alpha, beta);
    // Draw both numbers for every beam, so that a dropout does not shift the others' noise.
    const double g = noise.gaussian();
    const double u = noise.uniform();
    const auto hit = intersect(site, X_WS.translation(), X_WS.linear() * d_S, s.max_range);
    if (!hit || u < lost) continue;
    const double range = hit->t + s.range_noise * g;
    if (!(range > 0.0) || range > s.max_range) continue;
    ping.p_V[b] = s.X_VS * (range * d_S);
    ++ping.returns;
  }
  return ping;
}

PointCloud assemble_sweep(std::span<const SonarPing> pings, const SonarSettings& s, const Iso3& X_WV_ref) {
  PointCloud cloud;
  cloud.width = s.beams;
  cloud.height = s.pings;
  cloud.points.assign(s.beams * s.pings, Vec3::Constant(kNaN));
  const Iso3 X_VrefW = X_WV_ref.inverse();
  for (const SonarPing& ping : pings) {
    if (ping.row >= s.pings || ping.p_V.size() != s.beams) continue;
    const Iso3 X = X_VrefW * ping.X_WV_nav;
    for (std::size_t b = 0; b < s.beams; ++b)
      if (ping.p_V[b].allFinite()) cloud.points[ping.row * s.beams + b] = X * ping.p_V[b];
  }
  return cloud;
}

PointCloud mosaic(std::span<const PointCloud> sweeps) {
  if (sweeps.empty()) return {};
  PointCloud out = sweeps.front();
  std::vector<double> xs, ys, zs;
  for (std::size_t i = 0; i < out.points.size(); ++i) {
    xs.clear();
    ys.clear();
    zs.clear();
    for (const PointCloud& s : sweeps)
      if (i < s.points.size() && s.points[i].allFinite()) {
        xs.push_back(s.points[i].x());
        ys.push_back(s.points[i].y());
        zs.push_back(s.points[i].z());
      }
    if (xs.empty()) {
      out.points[i] = Vec3::Constant(kNaN);
      continue;
    }
    auto median = [](std::vector<double>& v) {
      const std::size_t m = v.size() / 2;
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
      double hi = v[m];
      if (v.size() % 2 == 1) return hi;
      const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m));
      return (lo + hi) / 2;
    };
    out.points[i] = Vec3(median(xs), median(ys), median(zs));
  }
  return out;
}

std::vector<cloud::DvlBeam> ping_dvl(const WorkSite& site, const DvlSettings& s, const Iso3& X_WV_true, Noise& noise) {
  std::vector<cloud::DvlBeam> beams;
  const double off = s.beam_angle_deg * kDeg;
  for (int k = 0; k < 4; ++k) {
    const double azimuth = (45.0 + 90.0 * k) * kDeg;
    const Vec3 d_V(std::sin(off) * std::cos(azimuth), std::sin(off) * std::sin(azimuth), -std::cos(off));
    const double g = noise.gaussian();
    const auto hit = intersect(site, X_WV_true * s.p_V, X_WV_true.linear() * d_V, 50.0);
    beams.push_back({s.p_V, d_V, hit ? hit->t + s.range_noise * g : kNaN});
  }
  return beams;
}

bool Navigation::ideal() const {
  return settings_.position_noise == 0.0 && settings_.attitude_noise_deg == 0.0 && settings_.drift_W.isZero() &&
         jump_W_.isZero();
}

Iso3 Navigation::measure(const Iso3& X_WV_true, double t) {
  if (ideal()) return X_WV_true;
  Iso3 X = X_WV_true;
  const Vec3 n_p(noise_.gaussian(), noise_.gaussian(), noise_.gaussian());
  const Vec3 n_r(noise_.gaussian(), noise_.gaussian(), noise_.gaussian());
  X.translation() += settings_.drift_W * t + settings_.position_noise * n_p + jump_W_;
  const Vec3 rot = settings_.attitude_noise_deg * kDeg * n_r;
  if (rot.norm() > 0.0) X.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix() * X.linear();
  return X;
}

Eigen::VectorXd read_encoders(const Eigen::VectorXd& q_true) {
  return (q_true / kEncoderResolution).array().round() * kEncoderResolution;
}

}  // namespace aimpath::rehearsal
