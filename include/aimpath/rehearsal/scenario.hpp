// A rehearsal's scenario: the work site, the water, the vehicle's sensors, the scripted
// operator (camera pan/tilt per target, mode, template, speed) and the thresholds the run
// is judged by. A JSON document "aimpath.scenario/1" (docs/simulator.md, "Scenario
// files"); three are built in (data/scenarios/, compiled into the library): 
// pipeline-cleaning (the paper's Fig. 8), sediment-sampling (Fig. 3) and rough-transect.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/path/planner.hpp"
#include "aimpath/rehearsal/site.hpp"
#include "aimpath/sim/current.hpp"

namespace aimpath::rehearsal {

inline constexpr const char* kScenarioFormat = "aimpath.scenario/1";

/// The multibeam sonar (the paper's §6: 32 × 32, a unidirectional scan): a fan of `beams`
/// across-track per ping; each ping steps the head's tilt from tilt_min to tilt_max, so
/// `pings` pings at ping_rate_hz make one sweep (scene::SonarSpec's beam directions).
struct SonarSettings {
  Iso3 X_VS = Iso3(Eigen::Translation3d(0.0, 0.0, -0.5));
  std::size_t beams = 32, pings = 32;
  double fan_deg = 60.0, tilt_min_deg = 0.0, tilt_max_deg = 65.0;
  double max_range = 5.0;      // m: no echo beyond (NaN)
  double range_noise = 0.005;  // m, σ of the Gaussian range noise
  double dropout = 0.0;        // fraction of returns lost (NaN), 0..1
  double ping_rate_hz = 10.0;
  std::size_t sweeps = 1;      // sweeps of the mosaic (each grid place: the median)
};

/// The DVL: four beams in a Janus cross, beam_angle_deg off the vertical, from p_V.
struct DvlSettings {
  Vec3 p_V = Vec3(0.0, 0.0, -0.45);
  double beam_angle_deg = 30.0;
  double range_noise = 0.002;  // m
};

/// The navigation's vehicle pose against the truth: ideal by default.
struct NavigationSettings {
  double position_noise = 0.0;      // m, σ per axis per reading (white)
  double attitude_noise_deg = 0.0;  // σ per axis per reading
  Vec3 drift_W = Vec3::Zero();      // m/s: the position estimate walks off at this rate
};

/// The pan/tilt camera on the vehicle: its position and the picture's size.
struct CameraSettings {
  Vec3 p_V = Vec3(0.30, 0.0, -0.30);
  int width = 320, height = 240;
  double hfov_deg = 60.0;
};

/// One indication of the scripted operator: the camera's pan/tilt when the button is
/// pressed (path::pan_tilt_direction_deg).
struct OperatorAim {
  double pan_deg = 0.0, tilt_deg = 60.0;
};

/// What the scripted operator does: the surface model (the sonar mosaic's mesh, or the
/// DVL's plane for a flat bottom), the mode, the targets, the template and the tool speed.
struct OperatorScript {
  enum class Surface { kSonar, kDvl };
  Surface surface = Surface::kSonar;
  path::PlanMode mode = path::PlanMode::kAuto;
  std::vector<OperatorAim> targets;
  std::string template_expression;  // template mode: y = f(x)
  double step = 0.0;                // flat: point spacing (0 = the targets only)
  bool bridge_gaps = false;
  double speed = 0.05;              // m/s, the tool
};

/// What the run must achieve to pass (metrics.json's verdict).
struct Thresholds {
  double tool_rms_mm = 10.0;         // tool position vs the planned path, world frame
  double tool_max_mm = 25.0;
  double approach_max_deg = 5.0;     // tool approach axis vs the planned one
  double surface_max_mm = 30.0;      // tool distance to the true surface while working
  double drift_max_mm = 50.0;        // vehicle position from its setpoint
  double torque_fraction_max = 1.0;  // peak |τ| / effort limit, every joint
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;  // the built-in's name or the file read
  std::uint64_t seed = 1;
  WorkSite site;
  Iso3 X_WV_start = Iso3::Identity();  // where the vehicle hovers
  Eigen::VectorXd q_start;             // the arm's pose while hovering (also its ballast trim)
  sim::CurrentParams current;
  SonarSettings sonar;
  DvlSettings dvl;
  NavigationSettings navigation;
  CameraSettings camera;
  double hover_s = 5.0;  // station keeping settles before the sweep
  OperatorScript operator_script;
  Thresholds thresholds;
};

/// The built-in scenarios' names, the default first.
std::vector<std::string> builtin_scenarios();

/// A built-in scenario's JSON text (as shipped in data/scenarios/NAME.json); empty when
/// there is no such built-in.
std::string_view builtin_scenario_text(std::string_view name);

/// Reads a scenario document. name stands for it in messages. Throws InputError with one
/// line naming name and the field ("my.json: site.pipe.radius: expected a number > 0,
/// found -0.1"; unknown fields are refused, so a typo is never ignored).
Scenario parse_scenario(std::string_view text, const std::string& name);

/// A built-in by name, else the file of that name. Throws IoError when it is neither a
/// built-in nor a readable file, InputError as parse_scenario.
Scenario load_scenario(const std::string& name_or_file);

}  // namespace aimpath::rehearsal
