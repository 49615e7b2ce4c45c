// Timing of the smoothed path (paper §6: program signals for the drives): constant tool
// speed along the path, the magnitude of the tool's acceleration vector limited at the
// start, at the stop and in curves (a trapezoidal speed profile on straight stretches,
// slower where tangential and centripetal acceleration meet), optionally the magnitude of
// its jerk vector too (an S-curve, slower in curves), sampled at the controller rate.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/motion/smooth.hpp"

namespace aimpath::motion {

/// The fastest controller rate accepted, Hz (samples 0.1 ms apart): a rate above it is a
/// typo, and would make millions of samples of a short path.
inline constexpr double kMaxRate = 1e4;

/// The most samples a timed trajectory may hold (at 100 Hz, 28 hours).
inline constexpr double kMaxTimedSamples = 1e7;

struct TimingOptions {
  double speed = 0.05;  // m/s, the cruise tool speed
  double accel = 0.1;   // m/s², bound on the magnitude of the tool's acceleration vector
                        // |p̈| = sqrt((dv/dt)² + (v²κ)²), tangential and centripetal together
  double rate = 100.0;  // Hz, the controller's sample rate
  double jerk = 0.0;    // m/s³, bound on the magnitude of the tool's jerk vector |d³p/dt³|
                        // (tangential and centripetal together, see time_path); 0 = none
};

/// The part of the operation's motion a sample belongs to: the joint-space move from where
/// the arm is to the start of the approach (and back), the straight approach along a from
/// the standoff down to the path's first point, the path itself, and the retreat back
/// along a from its last point.
enum class Phase { kTransit, kApproach, kPath, kRetreat };

/// "transit", "approach", "path", "retreat".
const char* to_string(Phase phase);

/// The phase named by to_string; nullopt for any other text.
std::optional<Phase> parse_phase(std::string_view name);

/// One controller sample of the tool (vehicle frame V).
struct TimedSample {
  double t = 0.0;         // s, from the start; strictly increasing
  double s = 0.0;         // m, arc length along the smoothed path
  Vec3 p = Vec3::Zero();  // p_VT
  Vec3 v = Vec3::Zero();  // m/s, tool velocity (speed × unit tangent)
  Vec3 a = Vec3::UnitZ() * -1.0;  // approach
  Vec3 n = Vec3::UnitX();         // direction of travel
  Vec3 o = Vec3::UnitY() * -1.0;  // a × n
  double speed = 0.0;             // m/s, |v|
  Phase phase = Phase::kPath;
};

/// A timed tool trajectory and what it was made with.
struct TimedTrajectory {
  std::vector<TimedSample> samples;
  TimingOptions timing;
  double tolerance = 0.0;               // smoothing bound used, metres
  double length = 0.0;                  // m, along the smoothed path
  double max_deviation = 0.0;           // m, smoothed vs planned polyline
  double max_approach_deviation = 0.0;  // rad, smoothed vs planned a

  double duration() const { return samples.empty() ? 0.0 : samples.back().t; }
};

/// Times the path. Samples at t_k = k / rate, plus a last sample at the end time T when T
/// is not on the grid (then the last step is shorter than 1/rate). Speed starts and ends at
/// 0, never exceeds options.speed, and (dv/dt)² + (v²κ)² <= accel² (κ the spline's
/// curvature) on a 1 mm arc-length table, dv/dt constant between its entries; a straight
/// path is the exact trapezoid. A single-point path gives one sample at t = 0.
///
/// With a jerk limit J, |p⃛| <= J for the tool's jerk vector. Along the path (arc length s,
/// speed v = ṡ, Frenet frame t, n, b, curvature κ, κ' = dκ/ds, torsion τ):
///   p⃛ = (s⃛ − κ² v³) t + (3 κ v s̈ + κ' v³) n + κ τ v³ b,
/// so in a curve the speed alone makes v³ sqrt(κ⁴ + κ'² + κ²τ²) (= v³ |d³p/ds³|). The
/// timing: (1) the speed is capped where that alone would take more than 0.8 J (the rest
/// left for changes of speed in curves); (2) the profile above, under that cap, is averaged
/// over a window of τ = 2A/J (the S-curve of a trapezoid: τ longer, the speed within the
/// profile's, the tangential acceleration within A and d³s/dt³ within J, at rest with no
/// acceleration at both ends; on a straight path exactly that); (3) the averaged motion's
/// |p̈| and |p⃛| (the formula, with the spline's derivatives) are checked on a grid 4× the
/// rate; where |p̈| > A the profile's acceleration bound is lowered, where |p⃛| > J the
/// tangential acceleration of the table steps the window averages there is lowered by
/// the share of the excess that is not the speed's, and the path is timed again (at most
/// 32 rounds). u(s) is then a C¹ cubic Hermite on the table, with Simpson arc lengths, so
/// the samples' third differences see the path's jerk, not the table's steps. The window is
/// one time for the whole path: a curve shorter than the tool runs in about τ is taken at
/// the speed averaged with its slower ends, below its own cap.
///
/// Throws InputError if speed, accel or rate is not finite and > 0, or jerk not finite
/// and >= 0; ProcessingError if the path would need more than 10⁷ samples, or (with a
/// jerk limit) the bounds are still broken after the rounds: the message names the arc
/// length and time where the jerk is over.
TimedTrajectory time_path(const SmoothPath& path, const TimingOptions& options);

/// The sample of path at spline parameter u, arc length s (m) and time t (s), moving at
/// speed (m/s): the pose of path.evaluate(u), the velocity along dp/du (zero where dp/du is).
TimedSample sample_at(const SmoothPath& path, double u, double s, double t, double speed);

/// The same motion run slower by factor k in (0, 1] (time stretched by 1/k: speeds × k,
/// accelerations × k²), resampled at the same rate by cubic Hermite interpolation of p
/// (with v) and of the orientation quaternion (Catmull-Rom tangents, renormalised). Throws InputError if k is not in (0, 1] or the
/// trajectory is empty.
TimedTrajectory time_scale(const TimedTrajectory& timed, double k);

}  // namespace aimpath::motion
