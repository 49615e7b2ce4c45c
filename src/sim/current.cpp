#include "aimpath/sim/current.hpp"

#include <cmath>
#include <random>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::sim {
namespace {

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

Current::Current(const CurrentParams& p) : params_(p) {
  const bool finite = std::isfinite(p.speed) && std::isfinite(p.direction_deg) && std::isfinite(p.gust_rms) &&
                      std::isfinite(p.gust_period_min) && std::isfinite(p.gust_period_max);
  if (!finite) throw InputError("current: values must be finite");
  if (p.speed < 0.0) throw InputError("current: speed must be >= 0, found " + std::to_string(p.speed));
  if (p.gust_rms < 0.0) throw InputError("current: gust RMS must be >= 0, found " + std::to_string(p.gust_rms));
  if (!(p.gust_period_min > 0.0) || p.gust_period_max < p.gust_period_min)
    throw InputError("current: gust periods must satisfy 0 < min <= max, found " + std::to_string(p.gust_period_min) +
                     ", " + std::to_string(p.gust_period_max));
  const double dir = p.direction_deg * M_PI / 180.0;
  mean_ = Vec3(std::cos(dir), std::sin(dir), 0.0) * p.speed;
  std::mt19937_64 rng(p.seed);
  // RMS of a sum of K sinusoids of amplitude A each: A·sqrt(K/2).
  const double amplitude = p.gust_rms / std::sqrt(kComponents / 2.0);
  for (int axis = 0; axis < 3; ++axis) {
    for (auto& w : waves_[axis]) {
      const double period = p.gust_period_min + (p.gust_period_max - p.gust_period_min) * uniform01(rng);
      w.omega = 2.0 * M_PI / period;
      w.phase = 2.0 * M_PI * uniform01(rng);
      w.amplitude = amplitude * (axis == 2 ? 0.25 : 1.0);
    }
  }
}

Vec3 Current::velocity(double t) const {
  Vec3 v = mean_;
  for (int axis = 0; axis < 3; ++axis)
    for (const auto& w : waves_[axis]) v[axis] += w.amplitude * std::sin(w.omega * t + w.phase);
  return v;
}

Vec3 Current::acceleration(double t) const {
  Vec3 a = Vec3::Zero();
  for (int axis = 0; axis < 3; ++axis)
    for (const auto& w : waves_[axis]) a[axis] += w.amplitude * w.omega * std::cos(w.omega * t + w.phase);
  return a;
}

}  // namespace aimpath::sim
