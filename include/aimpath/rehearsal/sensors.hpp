// The vehicle's sensors, measured on the true state and the exact site with seeded noise:
// the multibeam sonar (pings assembled into an organized sweep in the vehicle frame, and a
// mosaic of sweeps), the DVL's four beams, the navigation's pose (ideal, or noisy and
// drifting), the arm's joint encoders. The same seed gives the same readings.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "aimpath/cloud/dvl_beams.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/rehearsal/scenario.hpp"
#include "aimpath/rehearsal/site.hpp"

namespace aimpath::rehearsal {

/// Seeded draws, done by hand from std::mt19937_64 (whose sequence the standard fixes), so
/// that a seed gives the same noise with every standard library.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : engine_(seed) {}
  double uniform();   // [0, 1), 53 bits
  double gaussian();  // N(0, 1), Box–Muller
 private:
  std::mt19937_64 engine_;
};

/// One ping: the fan's returns at one tilt of the head, in V at the moment of the ping
/// (NaN where there is no echo: beyond max_range, a dropout, a miss).
struct SonarPing {
  std::size_t row = 0;             // the tilt step, 0 .. pings − 1
  double t = 0.0;                  // s, simulation time
  Iso3 X_WV_nav = Iso3::Identity();  // the navigation's pose then
  std::vector<Vec3> p_V;           // beams
  std::size_t returns = 0;         // finite points
};

/// Beam direction in the sonar frame for across-track angle α and tilt β (scene::SonarSpec):
/// (cos α sin β, sin α, −cos α cos β).
Vec3 sonar_beam_S(double alpha_rad, double beta_rad);

/// Pings row `row` of a sweep from the true vehicle pose X_WV_true: each beam's exact first
/// hit on the site (intersect) plus Gaussian range noise σ = range_noise, lost with
/// probability dropout (or extra_dropout, for the sonar-dropout fault), none beyond
/// max_range. Throws InputError for row >= settings.pings.
SonarPing ping_sonar(const WorkSite& site, const SonarSettings& settings, const Iso3& X_WV_true, std::size_t row,
                     double t, const Iso3& X_WV_nav, Noise& noise, double extra_dropout = 0.0);

/// A sweep's pings (one per row, any order) as an organized cloud, width = beams, height =
/// pings, in the frame V_ref of the navigation's pose X_WV_ref: each ping's points moved by
/// X_WV_ref⁻¹ X_WV_nav(ping). Missing rows stay NaN.
PointCloud assemble_sweep(std::span<const SonarPing> pings, const SonarSettings& settings, const Iso3& X_WV_ref);

/// The mosaic of several sweeps of the same grid: per place the median of the finite
/// values (NaN when none). Precondition: equal sizes.
PointCloud mosaic(std::span<const PointCloud> sweeps);

/// The DVL's four beams (azimuths 45°, 135°, 225°, 315°, beam_angle off −z) from the true
/// pose: the exact range on the site plus noise, in V. A beam that finds nothing within
/// 50 m has range NaN.
std::vector<cloud::DvlBeam> ping_dvl(const WorkSite& site, const DvlSettings& settings, const Iso3& X_WV_true,
                                     Noise& noise);

/// The navigation: the true pose plus a drift that grows at drift_W and white noise per
/// reading; jump() adds a step (the nav-jump fault).
class Navigation {
 public:
  Navigation(const NavigationSettings& settings, std::uint64_t seed) : settings_(settings), noise_(seed) {}
  Iso3 measure(const Iso3& X_WV_true, double t);
  void jump(const Vec3& offset_W) { jump_W_ += offset_W; }
  bool ideal() const;

 private:
  NavigationSettings settings_;
  Noise noise_;
  Vec3 jump_W_ = Vec3::Zero();
};

/// Joint encoders: the true joint positions quantized to `resolution` (rad or m).
inline constexpr double kEncoderResolution = 1e-5;  // rad: a 19-bit absolute encoder
Eigen::VectorXd read_encoders(const Eigen::VectorXd& q_true);

}  // namespace aimpath::rehearsal
