#include "aimpath/sim/closed_loop.hpp"

#include "aimpath/core/error.hpp"

namespace aimpath::sim {

ClosedLoop::ClosedLoop(const ClosedLoopOptions& options)
    : options_(options), world_(options.world), station_keeping_(world_, options.station_keeping) {
  if (world_.has_arm()) arm_.emplace(world_, options.arm);
  X_WD_ = world_.X_WV();
  const auto n = static_cast<Eigen::Index>(world_.dof());
  reference_.q = world_.q();
  reference_.qd = Eigen::VectorXd::Zero(n);
  reference_.qdd = Eigen::VectorXd::Zero(n);
  arm_out_.tau = Eigen::VectorXd::Zero(n);
  controls_.arm_torque = Eigen::VectorXd::Zero(n);
  controls_.thrust_command = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(world_.options().thrusters.size()));
  sk_out_.thrust_command = controls_.thrust_command;
}

void ClosedLoop::set_arm_reference(const ArmReference& reference) {
  const auto n = static_cast<Eigen::Index>(world_.dof());
  if (reference.q.size() != n || reference.qd.size() != n || reference.qdd.size() != n)
    throw InputError("closed loop: the arm reference needs " + std::to_string(n) + " values in q, qd, qdd");
  reference_ = reference;
}

void ClosedLoop::step() {
  const double dt = world_.options().timestep;
  Vec6 feedforward = Vec6::Zero();
  if (arm_) {
    arm_out_ = arm_->update(world_, reference_);
    controls_.arm_torque = arm_out_.tau;
    if (options_.reaction_feedforward) feedforward = arm_out_.vehicle_wrench_V;
  }
  if (options_.station_keeping_on) {
    sk_out_ = X_WV_measured_ ? station_keeping_.update(world_, *X_WV_measured_, X_WD_, feedforward, dt)
                             : station_keeping_.update(world_, X_WD_, feedforward, dt);
    controls_.thrust_command = sk_out_.thrust_command;
  }
  world_.step(controls_);
}

}  // namespace aimpath::sim
