// A tool trajectory on the surface: the product of the method (paper §3–5).
// Tool frame (Paul's n-o-a): a = approach, a unit vector from the tool into the surface
// (on a plane a = m; on a mesh a = −outward normal); n = unit direction of travel,
// orthogonal to a; o = a × n. Rotation R_VT = [n o a] (columns).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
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

/// "flat", "transect", "template".
std::string to_string(Mode mode);

}  // namespace aimpath::path
