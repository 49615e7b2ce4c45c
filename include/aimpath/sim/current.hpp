// The water's velocity: a constant current (speed and direction) plus seeded slow gusts.
// Uniform in space (the vehicle is small against the eddies of a tidal current); a sum of
// sinusoids in time, so the velocity is smooth and its derivative exact.
#pragma once

#include <array>
#include <cstdint>

#include "aimpath/core/types.hpp"

namespace aimpath::sim {

struct CurrentParams {
  double speed = 0.0;          // m/s, the mean current
  double direction_deg = 0.0;  // the direction the water flows to, about +z from +x (world)
  double gust_rms = 0.0;       // m/s, RMS of each horizontal gust component (vertical: 1/4 of it)
  double gust_period_min = 10.0, gust_period_max = 60.0;  // s: "slow" gusts
  std::uint64_t seed = 1;
};

/// v_c(t) in the world frame (z up). Same seed, same gusts on every platform (the
/// generator is std::mt19937_64, whose sequence the standard fixes, and the draws are
/// done by hand, not by a library distribution).
class Current {
 public:
  /// Throws InputError if a value is not finite, speed or gust_rms < 0, or the periods are
  /// not 0 < min <= max.
  explicit Current(const CurrentParams& params = {});

  Vec3 velocity(double t) const;      // m/s, world frame
  Vec3 acceleration(double t) const;  // m/s², d/dt velocity(t)
  const CurrentParams& params() const { return params_; }

  static constexpr int kComponents = 4;  // sinusoids per axis

 private:
  CurrentParams params_;
  Vec3 mean_ = Vec3::Zero();
  struct Wave {
    double amplitude = 0.0, omega = 0.0, phase = 0.0;
  };
  std::array<std::array<Wave, kComponents>, 3> waves_{};
};

}  // namespace aimpath::sim
