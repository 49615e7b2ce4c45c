// Pan and tilt by a gamepad (GLFW's joysticks with a gamepad mapping): the left stick
// turns the camera at a rate proportional to its deflection beyond a dead zone, A sets a
// target, B is STOP. Pure logic on a state laid out as GLFWgamepadstate, so it is tested
// without a device; the window copies glfwGetGamepadState into it every frame.
#pragma once

namespace aimpath::gui {

/// One reading of a gamepad, as GLFWgamepadstate: buttons 1 when pressed (GLFW's order:
/// A, B, X, Y, left bumper, right bumper, back, start, guide, left thumb, right thumb, dpad
/// up, right, down, left); axes −1..1 (left x, left y (down positive), right x, right y,
/// left trigger, right trigger).
struct GamepadState {
  unsigned char buttons[15] = {};
  float axes[6] = {};
};

inline constexpr int kGamepadButtonA = 0, kGamepadButtonB = 1;
inline constexpr int kGamepadAxisLeftX = 0, kGamepadAxisLeftY = 1;

struct GamepadOptions {
  double dead_zone = 0.15;      // |axis| below this is rest (sticks do not centre at 0)
  double max_rate_deg_s = 30.0; // full deflection turns the camera this fast
  double max_step_s = 0.1;      // a frame longer than this counts as this long (no jump after a stall)
};

/// What a reading asks for: turn by (dpan, dtilt) degrees (stick right: pan right, i.e.
/// negative, as the right arrow; stick down: tilt down, positive), and a target set or
/// STOP on a button's press (not while it is held).
struct GamepadCommand {
  double dpan_deg = 0.0;
  double dtilt_deg = 0.0;
  bool set_target = false;
  bool stop = false;
};

/// An axis value beyond the dead zone rescaled to 0..±1 (0 inside it; ±1 at full
/// deflection, continuous at the zone's edge).
double stick_rate(float axis, double dead_zone);

class GamepadInput {
 public:
  explicit GamepadInput(GamepadOptions options = {}) : options_(options) {}
  /// The command of reading state after dt_s seconds since the last one (>= 0).
  GamepadCommand update(const GamepadState& state, double dt_s);
  /// Forgets the buttons held (the gamepad was disconnected).
  void reset();

 private:
  GamepadOptions options_;
  bool held_target_ = false, held_stop_ = false;
};

}  // namespace aimpath::gui
