#include "aimpath/surface/level.hpp"

#include <Eigen/Geometry>

namespace aimpath::surface {

Iso3 level_transform(const Plane& plane, const Vec3& sensor_V) {
  // m points from V's origin towards the plane; up is away from the plane, to the sensor.
  const Vec3 up = plane.signed_distance(sensor_V) > 0.0 ? Vec3(plane.m) : Vec3(-plane.m);
  Iso3 X = Iso3::Identity();
  X.linear() = Eigen::Quaterniond::FromTwoVectors(up.normalized(), Vec3::UnitZ()).toRotationMatrix();
  return X;
}

Iso3 level_transform(const PointCloud& cloud, const PlaneFitOptions& options) {
  return level_transform(fit_plane(cloud, options).plane, cloud.sensor_V);
}

}  // namespace aimpath::surface
