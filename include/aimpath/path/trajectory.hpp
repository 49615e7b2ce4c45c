// A tool trajectory on the surface: the product of the method (paper §3–5).
// Tool frame (Paul's n-o-a): a = approach, a unit vector from the tool into the surface
// (on a plane a = m; on a mesh a = −outward normal); n = unit direction of travel,
// orthogonal to a; o = a × n. Rotation R_VT = [n o a] (columns).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::path {

enum class Mode { kFlat, kTransect, kTemplate };

struct TrajectoryPoint {
  Vec3 p = Vec3::Zero();  // p_VT: tool point in V
  Vec3 a = Vec3::Zero();  // approach, into the surface
  Vec3 n = Vec3::Zero();  // direction of travel, ⟂ a
  Vec3 o = Vec3::Zero();  // a × n
  double s = 0.0;         // arc length from the first point, metres
  int segment = 0;        // i for the part between targets A_i and A_{i+1} (0-based)
  std::optional<std::uint32_t> triangle;  // face the point lies on (mesh modes)
  bool bridge = false;    // on a straight segment joining a gap (--bridge-gaps)
};

struct Trajectory {
  Mode mode = Mode::kFlat;
  std::vector<Vec3> targets;  // A_i in V
  std::vector<TrajectoryPoint> points;
};

/// The most points a trajectory may hold (every mode): at 1 cm steps, 10 km of path. More
/// is a typo in a step or a flood of targets; a TRAJ.json of that size is ~0.5 GB.
inline constexpr std::size_t kMaxTrajectoryPoints = 1'000'000;

/// Throws InputError "<what> gives <points> points, more than the 1000000 a trajectory may
/// hold (<advice>)" when points > kMaxTrajectoryPoints; points may be an estimate made
/// before anything is allocated (it may be inf or nan: both refused).
void check_point_count(double points, std::string_view what, std::string_view advice);

/// "flat", "transect", "template".
std::string to_string(Mode mode);

/// Inverse of to_string; nullopt for any other text.
std::optional<Mode> mode_from_string(std::string_view text);

/// Completes every point's frame from p and a (a must be unit): n = unit direction from p
/// to the next distinct point projected orthogonal to a; the last point, and a point whose
/// next step is parallel to a or zero, keeps the previous point's n (the first such points
/// take the next valid n); o = a × n; s = cumulative arc length of p. Throws
/// ProcessingError if a is not unit (point index 1-based) or if no point has a valid
/// travel direction (all points coincide) and there is more than one point; a single point
/// gets any n ⟂ a.
void complete_frames(Trajectory& trajectory);

/// As complete_frames, on points [first, last) only; s continues from points[first - 1]
/// when first > 0. Used to complete one segment at a time.
void complete_frames(Trajectory& trajectory, std::size_t first, std::size_t last);

/// Moves every tool point by standoff metres along −a (the tool held off the surface),
/// then recomputes s. n, o, a are unchanged. Throws InputError if standoff is not finite.
void apply_standoff(Trajectory& trajectory, double standoff);

}  // namespace aimpath::path
