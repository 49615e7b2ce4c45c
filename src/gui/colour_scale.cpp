#include "aimpath/gui/colour_scale.hpp"

#include <algorithm>
#include <cmath>

namespace aimpath::gui {

Vec3f accuracy_colour(double sigma_deg, double warn_deg) {
  const double ratio = std::isfinite(sigma_deg) && warn_deg > 0.0 ? sigma_deg / warn_deg : 1.0;
  const float h = static_cast<float>(std::clamp(ratio, 0.0, 1.0));
  const Vec3f green(0.1f, 0.9f, 0.1f), yellow(0.95f, 0.9f, 0.1f), red(0.95f, 0.1f, 0.1f);
  return h < 0.5f ? Vec3f(green + (yellow - green) * (2.0f * h)) : Vec3f(yellow + (red - yellow) * (2.0f * h - 1.0f));
}

}  // namespace aimpath::gui
