// Small geometric helpers more than one stage needs: the closest point on a triangle and
// a pose from position and roll, pitch, yaw.
#pragma once

#include <cmath>

#include "aimpath/core/types.hpp"

namespace aimpath {

/// Closest point to p on triangle (v0, v1, v2) (Ericson, Real-Time Collision Detection
/// §5.1.5: Voronoi regions of vertices, edges, face).
inline Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& v0, const Vec3& v1, const Vec3& v2) {
  const Vec3 ab = v1 - v0, ac = v2 - v0, ap = p - v0;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return v0;
  const Vec3 bp = p - v1;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return v1;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return v0 + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - v2;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return v2;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return v0 + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return v1 + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (v2 - v1);
  }
  const double denom = 1.0 / (va + vb + vc);
  return v0 + ab * (vb * denom) + ac * (vc * denom);
}

/// A pose from a position (metres) and roll, pitch, yaw (degrees) in the URDF convention:
/// R = Rz(yaw) · Ry(pitch) · Rx(roll), fixed axes (an arm's --mount, a --transform).
inline Iso3 pose_from_xyz_rpy_deg(double x, double y, double z, double roll_deg, double pitch_deg, double yaw_deg) {
  constexpr double d = M_PI / 180.0;
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(x, y, z);
  X.linear() = (Eigen::AngleAxisd(yaw_deg * d, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch_deg * d, Vec3::UnitY()) *
                Eigen::AngleAxisd(roll_deg * d, Vec3::UnitX()))
                   .toRotationMatrix();
  return X;
}

}  // namespace aimpath
