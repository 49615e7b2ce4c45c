// The accuracy colour scale at its anchors and between them: green at 0, yellow at half
// the warning, red at the warning and beyond (and for a value that is not finite), linear
// in between.
#include "aimpath/gui/colour_scale.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace aimpath::gui {
namespace {

constexpr float kExact = 1e-6f;  // float rounding of a few products

TEST(ColourScale, AccuracyIsGreenYellowRed) {
  const double warn = 3.0;
  EXPECT_LT((accuracy_colour(0.0, warn) - Vec3f(0.1f, 0.9f, 0.1f)).norm(), kExact);
  EXPECT_LT((accuracy_colour(1.5, warn) - Vec3f(0.95f, 0.9f, 0.1f)).norm(), kExact);
  EXPECT_LT((accuracy_colour(3.0, warn) - Vec3f(0.95f, 0.1f, 0.1f)).norm(), kExact);
  EXPECT_LT((accuracy_colour(30.0, warn) - Vec3f(0.95f, 0.1f, 0.1f)).norm(), kExact);
  EXPECT_LT((accuracy_colour(std::nan(""), warn) - Vec3f(0.95f, 0.1f, 0.1f)).norm(), kExact);
  EXPECT_LT((accuracy_colour(-1.0, warn) - accuracy_colour(0.0, warn)).norm(), kExact);
  // A quarter of the warning: half-way from green to yellow.
  EXPECT_LT((accuracy_colour(0.75, warn) - Vec3f(0.525f, 0.9f, 0.1f)).norm(), kExact);
  // Red grows and green falls as the error grows.
  for (double s = 0.0; s < 3.0; s += 0.25) {
    EXPECT_LE(accuracy_colour(s, warn).x(), accuracy_colour(s + 0.25, warn).x() + kExact);
    EXPECT_GE(accuracy_colour(s, warn).y(), accuracy_colour(s + 0.25, warn).y() - kExact);
  }
}

}  // namespace
}  // namespace aimpath::gui
