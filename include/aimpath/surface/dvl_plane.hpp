// Seabed plane from DVL ranges (paper §3, Eq. (1)): the bottom points of three or more
// beams, the plane through them exactly (3) or by least squares (4+).
#pragma once

#include <vector>

#include "aimpath/cloud/dvl_beams.hpp"
#include "aimpath/surface/plane_fit.hpp"

namespace aimpath::surface {

using cloud::DvlBeam;

struct DvlPlaneOptions {
  double flat_rms = 0.01;  // flat = rms of the beam residuals <= flat_rms (metres)
};

/// Eq. (1) plane through the bottom points origin_V + range · unit(direction_V): exact for
/// 3 beams, least squares for more. residuals[i] is beam i's signed distance m·p_i - d,
/// so an object under one beam shows as that beam's large residual; every beam counts as
/// an inlier (inlier_threshold = max_abs_residual). Throws InputError naming the beam by its JSON path ("beams[2]: range 0, expected > 0")
/// for a non-finite origin, a zero or non-finite direction, a range that is <= 0 or NaN,
/// two beams parallel or with the same bottom point, fewer than 3 beams, or collinear
/// bottom points.
PlaneFit dvl_plane(const std::vector<DvlBeam>& beams, const DvlPlaneOptions& options = {});

}  // namespace aimpath::surface
