// A program outside the aimpath tree, built against the installed package: the target
// on the plane z = -1.5 of a ray at 45° down from the origin is (1.5, 0, -1.5) (Eq. 5).
#include <aimpath/path/targets.hpp>

#include <cmath>
#include <cstdio>

int main() {
  aimpath::Plane plane;
  plane.m = aimpath::Vec3(0, 0, -1);
  plane.d = 1.5;
  aimpath::path::Indication ray;
  ray.origin_V = aimpath::Vec3::Zero();
  ray.direction_V = aimpath::Vec3(1, 0, -1);
  const aimpath::Vec3 a = aimpath::path::target_on_plane(plane, ray);
  const bool ok = (a - aimpath::Vec3(1.5, 0, -1.5)).norm() < 1e-12;
  std::printf("%s: A = (%g, %g, %g)\n", ok ? "ok" : "WRONG", a.x(), a.y(), a.z());
  return ok ? 0 : 1;
}
