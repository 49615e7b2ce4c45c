// The gamepad's pan/tilt against what the sticks and buttons say: nothing inside the dead
// zone, a rate proportional to the deflection beyond it (the full rate at full deflection),
// the arrow keys' directions, and a target or STOP once per press.
#include "aimpath/gui/gamepad.hpp"

#include <gtest/gtest.h>

#include <GLFW/glfw3.h>

#include <cmath>
#include <type_traits>

namespace aimpath::gui {
namespace {

TEST(Gamepad, TheStateIsLaidOutAsGlfwsAndCopiesFromIt) {
  static_assert(sizeof(GamepadState) == sizeof(GLFWgamepadstate));
  static_assert(offsetof(GamepadState, axes) == offsetof(GLFWgamepadstate, axes));
  EXPECT_EQ(kGamepadButtonA, GLFW_GAMEPAD_BUTTON_A);
  EXPECT_EQ(kGamepadButtonB, GLFW_GAMEPAD_BUTTON_B);
  EXPECT_EQ(kGamepadAxisLeftX, GLFW_GAMEPAD_AXIS_LEFT_X);
  EXPECT_EQ(kGamepadAxisLeftY, GLFW_GAMEPAD_AXIS_LEFT_Y);
}

TEST(Gamepad, TheDeadZoneIsRestAndFullDeflectionIsTheFullRate) {
  const double dz = 0.15;
  EXPECT_EQ(stick_rate(0.0f, dz), 0.0);
  EXPECT_EQ(stick_rate(0.149f, dz), 0.0);
  EXPECT_EQ(stick_rate(-0.149f, dz), 0.0);
  EXPECT_DOUBLE_EQ(stick_rate(1.0f, dz), 1.0);
  EXPECT_DOUBLE_EQ(stick_rate(-1.0f, dz), -1.0);
  EXPECT_NEAR(stick_rate(0.575f, dz), 0.5, 1e-6);  // half-way between the zone and the end
  EXPECT_LT(stick_rate(0.151f, dz), 0.01);          // continuous at the zone's edge
  EXPECT_EQ(stick_rate(std::nanf(""), dz), 0.0);
  EXPECT_DOUBLE_EQ(stick_rate(3.0f, dz), 1.0);      // out of range: clamped

  GamepadInput pad(GamepadOptions{0.15, 30.0, 0.1});
  GamepadState s;
  s.axes[kGamepadAxisLeftX] = 0.1f;  // a stick that does not centre
  s.axes[kGamepadAxisLeftY] = -0.12f;
  GamepadCommand c = pad.update(s, 0.016);
  EXPECT_EQ(c.dpan_deg, 0.0);
  EXPECT_EQ(c.dtilt_deg, 0.0);

  // Full right and down for 50 ms: pan right (negative, as the right arrow) and tilt down
  // (positive, as the down arrow), 30 deg/s each.
  s.axes[kGamepadAxisLeftX] = 1.0f;
  s.axes[kGamepadAxisLeftY] = 1.0f;
  c = pad.update(s, 0.05);
  EXPECT_NEAR(c.dpan_deg, -1.5, 1e-12);
  EXPECT_NEAR(c.dtilt_deg, 1.5, 1e-12);
  // A frame that stalled for 2 s counts as 0.1 s: no jump.
  c = pad.update(s, 2.0);
  EXPECT_NEAR(c.dpan_deg, -3.0, 1e-12);
  // Half deflection up-left: half the rate.
  s.axes[kGamepadAxisLeftX] = -0.575f;
  s.axes[kGamepadAxisLeftY] = -0.575f;
  c = pad.update(s, 0.1);
  EXPECT_NEAR(c.dpan_deg, 1.5, 1e-5);
  EXPECT_NEAR(c.dtilt_deg, -1.5, 1e-5);
}

TEST(Gamepad, AButtonActsOncePerPress) {
  GamepadInput pad;
  GamepadState s;
  int targets = 0, stops = 0;
  const unsigned char a_presses[] = {0, 1, 1, 1, 0, 0, 1, 0, 1, 1};  // three presses
  for (unsigned char a : a_presses) {
    s.buttons[kGamepadButtonA] = a;
    s.buttons[kGamepadButtonB] = a;
    const GamepadCommand c = pad.update(s, 0.016);
    targets += c.set_target;
    stops += c.stop;
  }
  EXPECT_EQ(targets, 3);
  EXPECT_EQ(stops, 3);
  // Held across a disconnect: the press after reset counts.
  pad.reset();
  EXPECT_TRUE(pad.update(s, 0.016).set_target);
}

}  // namespace
}  // namespace aimpath::gui
