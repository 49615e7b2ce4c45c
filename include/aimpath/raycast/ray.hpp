// Rays and hits: the vocabulary of ray casting (paper §4, Eq. 6–13).
#pragma once

#include <cstdint>
#include <limits>

#include "aimpath/core/types.hpp"

namespace aimpath::raycast {

/// A ray p(t) = origin + t·direction, t in [t_min, t_max] (paper Eq. 2). direction need
/// not be unit length; t is then in units of |direction|.
struct Ray {
  Vec3 origin = Vec3::Zero();     // P_i in V
  Vec3 direction = -Vec3::UnitZ();  // d_i in V
  double t_min = 0.0;
  double t_max = std::numeric_limits<double>::infinity();
};

/// A ray–triangle hit: point = origin + t·direction = w·V0 + u·V1 + v·V2 with w = 1 − u − v
/// (paper Eq. 6).
struct Hit {
  double t = 0.0;
  std::uint32_t triangle = 0;  // index into TriangleMesh::faces
  double u = 0.0;              // barycentric weight of V1
  double v = 0.0;              // barycentric weight of V2
  Vec3 point = Vec3::Zero();   // p_V of the hit

  double w() const { return 1.0 - u - v; }
};

}  // namespace aimpath::raycast
