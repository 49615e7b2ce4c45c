// The world with its controllers, one control step per physics step: the arm's computed
// torque tracks a joint reference, the station keeping holds a vehicle pose with the arm's
// reaction fed forward. What a scenario runner drives.
#pragma once

#include <optional>

#include "aimpath/sim/arm_control.hpp"
#include "aimpath/sim/station_keeping.hpp"
#include "aimpath/sim/world.hpp"

namespace aimpath::sim {

struct ClosedLoopOptions {
  WorldOptions world;
  StationKeepingGains station_keeping;
  ArmGains arm;
  bool station_keeping_on = true;    // off: thrusters commanded to zero
  bool reaction_feedforward = true;  // the arm's reaction wrench into the station keeping
};

class ClosedLoop {
 public:
  /// Throws as World, StationKeeping and ArmController do.
  explicit ClosedLoop(const ClosedLoopOptions& options = {});

  /// The pose to hold; initially the vehicle's start pose.
  void set_vehicle_setpoint(const Iso3& X_WD) { X_WD_ = X_WD; }
  /// The arm's reference for the next steps; initially its start pose, at rest.
  /// Throws InputError on a size mismatch.
  void set_arm_reference(const ArmReference& reference);
  /// The vehicle pose the station keeping holds on: the navigation's (nullopt: the true
  /// pose, the default). Set before each step when it changes.
  void set_measured_pose(const std::optional<Iso3>& X_WV_measured) { X_WV_measured_ = X_WV_measured; }
  /// One step of the controllers and the physics.
  void step();

  World& world() { return world_; }
  const World& world() const { return world_; }
  const Iso3& vehicle_setpoint() const { return X_WD_; }
  const ArmReference& arm_reference() const { return reference_; }
  const StationKeepingOutput& station_keeping_output() const { return sk_out_; }
  const ArmDynamics& arm_output() const { return arm_out_; }
  const ClosedLoopOptions& options() const { return options_; }

 private:
  ClosedLoopOptions options_;
  World world_;
  StationKeeping station_keeping_;
  std::optional<ArmController> arm_;
  Iso3 X_WD_;
  std::optional<Iso3> X_WV_measured_;
  ArmReference reference_;
  StationKeepingOutput sk_out_;
  ArmDynamics arm_out_;
  Controls controls_;
};

}  // namespace aimpath::sim
