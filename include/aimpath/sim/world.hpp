// The simulated world: the vehicle (Table 1) as a free body in MuJoCo 2.2.2, the arm of
// data/arms/ as real bodies on it at its mount (MJCF generated from the same ArmModel the
// IK uses, masses and inertias from the same URDF), the thrusters as MuJoCo actuators, and
// the Fossen hydrodynamics applied every step. Model and state as MuJoCo keeps them
// (mjModel / mjData, owned here); docs/simulator.md describes the frames and coefficients.
// World frame W: z up, fixed to the sea floor; vehicle frame V: the design's (origin at the
// centre of buoyancy, x forward, y left, z up).
#pragma once

#include <Eigen/Core>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/sim/current.hpp"
#include "aimpath/sim/hydrodynamics.hpp"
#include "aimpath/sim/thrusters.hpp"

struct mjModel_;
struct mjData_;

namespace aimpath::sim {

struct VehicleParams {
  VehicleShape shape;           // Table 1: 1.2 × 0.9 × 1.5 m (L × W × H)
  double mass = 117.0;          // kg, Table 1
  double cg_below_cb = 0.05;    // m, BG: the metacentric height of a submerged body
};

/// The arm's links as cylinders (drag and buoyancy); the URDF gives no geometry.
struct ArmHydroParams {
  double diameter = 0.08;          // m
  double drag_coefficient = 1.1;   // cross-flow C_D of a circular cylinder, Re ~ 1e4-1e5
  int strips = 4;                  // per link, for the drag integral
};

/// A fixed piece of the work site as a MuJoCo geom of the world body (no contacts, no mass):
/// the seabed's mean plane, the pipeline, rocks, fouling. For a renderer and for mj_ray;
/// the physics does not touch it.
struct SceneryGeom {
  enum class Type { kPlane, kBox, kSphere, kCylinder, kEllipsoid };
  std::string name;
  Type type = Type::kBox;
  Iso3 X_WG = Iso3::Identity();  // geom frame in W (a cylinder's axis is its z)
  Vec3 size = Vec3::Constant(0.1);  // MuJoCo's size: half-extents / radius, half-length / radii
  std::array<float, 4> rgba{0.5f, 0.5f, 0.5f, 1.0f};
};

struct WorldOptions {
  VehicleParams vehicle;
  bool with_arm = true;
  /// URDF text of the arm: parsed by arm::parse_urdf (the IK's model) and read for the
  /// links' inertials. Default: the paper's arm.
  std::string arm_urdf = std::string(arm::paper_arm_urdf());
  Iso3 X_VB = arm::default_mount();
  /// The arm pose the vehicle is ballasted for (neutral, level) and starts in; empty = 0.
  Eigen::VectorXd q_trim;
  ArmHydroParams arm_hydro;
  /// kg·m² (kg for prismatic joints): the joint drives' reflected rotor inertia (MuJoCo's
  /// armature), which a URDF does not carry (a 1e-6 kg·m² rotor behind a 100:1 gear gives
  /// 0.01). 0: the URDF's dynamics exactly.
  double joint_armature = 0.0;
  std::vector<Thruster> thrusters = default_thrusters();
  double timestep = 0.002;     // s: 500 Hz
  Iso3 X_WV = Iso3::Identity();  // initial vehicle pose
  CurrentParams current;
  double water_density = kWaterDensity;
  /// The work site's fixed geometry, added to MuJoCo's world body.
  std::vector<SceneryGeom> scenery;
};

/// What the controllers command for one step.
struct Controls {
  Eigen::VectorXd arm_torque;      // dof(), N·m (clamped by MuJoCo to the URDF's effort)
  Eigen::VectorXd thrust_command;  // one per thruster, N (clamped to ±max_thrust)
};

/// How the world is ballasted (derived from the options in the constructor).
struct Ballast {
  double total_mass = 0.0;       // kg, vehicle + arm
  double vehicle_volume = 0.0;   // m³, displaced by the vehicle (neutral system)
  double arm_volume = 0.0;       // m³, displaced by the arm's links
  Vec3 r_G_V = Vec3::Zero();     // the vehicle body's centre of gravity in V (x, y: trim)
};

class World {
 public:
  /// Builds and compiles the model. Throws InputError for options out of range or an arm
  /// URDF that arm::parse_urdf refuses, with MuJoCo's message if it refuses the model.
  /// The first World sets MuJoCo's process-wide handlers: errors throw ProcessingError
  /// (instead of printing and exiting), warnings are silent (counted in mjData::warning).
  explicit World(const WorldOptions& options = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Advances one timestep: hydrodynamics at the current state, the controls, MuJoCo's
  /// step (implicit integrator). Throws InputError for controls of the wrong size or
  /// not finite, ProcessingError if MuJoCo reports an error or the state becomes unstable.
  void step(const Controls& controls);
  /// Steps with zero arm torque and zero thrust commands.
  void step();

  double time() const;
  Iso3 X_WV() const;                 // vehicle pose
  Vec6 nu_V() const;                 // vehicle twist in V: [R_WVᵀ v (origin of V); ω]
  Eigen::VectorXd q() const;         // arm joints (dof())
  Eigen::VectorXd qd() const;
  Eigen::VectorXd thrust() const;    // the thrusters' actual forces (first-order state), N
  /// The tool pose in V as MuJoCo's bodies place it (the "tool" site), for checking against
  /// arm::forward_kinematics.
  Iso3 simulated_X_VT();

  /// Sets the vehicle pose and twist (nu_V as nu_V()), the arm's joints and rates.
  void set_state(const Iso3& X_WV, const Vec6& nu_V, const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  void set_current(const CurrentParams& params);

  /// Thruster k fails from now on: it gives no thrust (its command and its first-order
  /// state are zeroed every step) and allocate() distributes over the others. Returns
  /// false when the others cannot produce every wrench (the allocation then stays over all
  /// and the failed one's share is simply lost). Throws InputError for k out of range.
  bool fail_thruster(std::size_t k);
  const std::vector<bool>& failed_thrusters() const { return failed_; }
  /// The thrusts for a body wrench about V in V (ThrustAllocator::allocate over the
  /// healthy thrusters; a failed one gets 0). One entry per thruster.
  AllocationResult allocate(const Vec6& tau_V) const;
  const Current& current() const { return current_; }

  const WorldOptions& options() const { return options_; }
  bool has_arm() const { return options_.with_arm; }
  std::size_t dof() const { return options_.with_arm ? arm_.dof() : 0; }
  const arm::ArmModel& arm_model() const { return arm_; }
  const HydroCoefficients& vehicle_hydro() const { return hydro_; }
  const Ballast& ballast() const { return ballast_; }
  const ThrustAllocator& allocator() const { return allocator_; }
  const std::string& mjcf() const { return mjcf_; }
  /// The vehicle's inertia per axis (rigid body + added mass), for controller gains.
  Vec6 vehicle_effective_inertia() const;

  const mjModel_* model() const { return model_.get(); }
  mjData_* data() { return data_.get(); }
  const mjData_* data() const { return data_.get(); }

  /// Writes into xfrc (nbody × 6, MuJoCo's xfrc_applied layout: world force and torque at
  /// each body's centre of mass) the hydrostatic and hydrodynamic forces for the state in d,
  /// whose kinematics and velocities (mj_kinematics, mj_comPos, mj_comVel) must be current.
  /// water_W / water_acc_W: the water's velocity and acceleration; with_vehicle: include the
  /// vehicle body's damping and added-mass terms (its buoyancy is always included).
  void hydrodynamic_forces(const mjData_* d, const Vec3& water_W, const Vec3& water_acc_W, bool with_vehicle,
                           double* xfrc) const;

  struct ArmBody;  // an arm link as simulated (src/sim/world.cpp)

 private:
  struct ModelDeleter { void operator()(mjModel_* m) const; };
  struct DataDeleter { void operator()(mjData_* d) const; };

  WorldOptions options_;
  arm::ArmModel arm_;
  std::vector<ArmBody> bodies_;
  HydroCoefficients hydro_;
  Ballast ballast_;
  ThrustAllocator allocator_;
  std::optional<ThrustAllocator> healthy_allocator_;  // over the thrusters not failed
  std::vector<std::size_t> healthy_index_;            // its columns' thruster indices
  std::vector<bool> failed_;
  Current current_;
  std::string mjcf_;
  std::unique_ptr<mjModel_, ModelDeleter> model_;
  std::unique_ptr<mjData_, DataDeleter> data_;
  int vehicle_body_ = -1;
  int tool_site_ = -1;
  std::vector<int> arm_body_ids_;
  std::vector<double> xfrc_scratch_;
};

}  // namespace aimpath::sim
