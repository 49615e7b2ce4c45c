#include "aimpath/gui/gamepad.hpp"

#include <algorithm>
#include <cmath>

namespace aimpath::gui {

double stick_rate(float axis, double dead_zone) {
  const double v = std::clamp(static_cast<double>(axis), -1.0, 1.0);
  if (!std::isfinite(v) || std::abs(v) <= dead_zone || dead_zone >= 1.0) return 0.0;
  return std::copysign((std::abs(v) - dead_zone) / (1.0 - dead_zone), v);
}

GamepadCommand GamepadInput::update(const GamepadState& state, double dt_s) {
  GamepadCommand c;
  const double dt = std::clamp(std::isfinite(dt_s) ? dt_s : 0.0, 0.0, options_.max_step_s);
  c.dpan_deg = -stick_rate(state.axes[kGamepadAxisLeftX], options_.dead_zone) * options_.max_rate_deg_s * dt;
  c.dtilt_deg = stick_rate(state.axes[kGamepadAxisLeftY], options_.dead_zone) * options_.max_rate_deg_s * dt;
  const bool target = state.buttons[kGamepadButtonA] != 0, stop = state.buttons[kGamepadButtonB] != 0;
  c.set_target = target && !held_target_;
  c.stop = stop && !held_stop_;
  held_target_ = target;
  held_stop_ = stop;
  return c;
}

void GamepadInput::reset() { held_target_ = held_stop_ = false; }

}  // namespace aimpath::gui
