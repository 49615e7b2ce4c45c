// Levelling a scan by its fitted plane: the rotation that turns the bottom's normal, on
// the sensor's side, onto +z, so that a scan recorded by a tilted camera lies flat in V.
#pragma once

#include "aimpath/core/types.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace aimpath::surface {

/// The rotation about V's origin (no translation) that levels fit: the smallest rotation
/// turning the plane's normal on the side of sensor_V (the side the scan was seen from)
/// onto +z, so the plane becomes horizontal below the sensor and the heading is kept as
/// far as a rotation onto +z allows. A sensor on the plane counts as on the side of V's
/// origin.
Iso3 level_transform(const Plane& plane, const Vec3& sensor_V);

/// level_transform of the plane fitted to cloud (fit_plane with options; its errors).
Iso3 level_transform(const PointCloud& cloud, const PlaneFitOptions& options = {});

}  // namespace aimpath::surface
