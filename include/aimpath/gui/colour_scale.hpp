// The 3D view's colour scale for the path's expected accuracy (path::QualityReport's
// angle_sigma_rad, the approach's 1σ error the scan allows): green when exact, yellow at
// half the warning threshold, red at it and beyond.
#pragma once

#include "aimpath/core/types.hpp"

namespace aimpath::gui {

/// The colour (components 0..1) of an expected approach error of sigma_deg against the
/// warning threshold warn_deg (> 0; path::kAccuracyWarnAngleDeg): linear from green (0)
/// through yellow (warn/2) to red (warn), red beyond it and for a value that is not finite.
Vec3f accuracy_colour(double sigma_deg, double warn_deg);

}  // namespace aimpath::gui
