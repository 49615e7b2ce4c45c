#include "aimpath/sim/arm_control.hpp"

#include <mujoco/mujoco.h>

#include <cmath>
#include <vector>

#include "aimpath/core/error.hpp"

namespace aimpath::sim {

struct ArmInverseDynamics::Workspace {
  struct Free {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };
  std::unique_ptr<mjData, Free> data;
  std::vector<double> xfrc, qfrc;
};

ArmInverseDynamics::ArmInverseDynamics(const World& world) : ws_(std::make_unique<Workspace>()) {
  if (!world.has_arm()) throw InputError("arm inverse dynamics: the world has no arm");
  ws_->data.reset(mj_makeData(world.model()));
  if (!ws_->data) throw ProcessingError("arm inverse dynamics: MuJoCo cannot allocate its data");
  ws_->xfrc.assign(static_cast<std::size_t>(6 * world.model()->nbody), 0.0);
  ws_->qfrc.assign(static_cast<std::size_t>(world.model()->nv), 0.0);
}

ArmInverseDynamics::~ArmInverseDynamics() = default;
ArmInverseDynamics::ArmInverseDynamics(ArmInverseDynamics&&) noexcept = default;
ArmInverseDynamics& ArmInverseDynamics::operator=(ArmInverseDynamics&&) noexcept = default;

ArmDynamics ArmInverseDynamics::compute(const World& world, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                        const Eigen::VectorXd& qdd) {
  const mjModel* m = world.model();
  mjData* d = ws_->data.get();
  const auto n = static_cast<Eigen::Index>(world.dof());
  if (q.size() != n || qd.size() != n || qdd.size() != n)
    throw InputError("arm inverse dynamics: q, qd, qdd need " + std::to_string(n) + " values each");
  const mjData* live = world.data();
  for (int i = 0; i < 7; ++i) d->qpos[i] = live->qpos[i];
  for (int i = 0; i < 6; ++i) d->qvel[i] = d->qacc[i] = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    d->qpos[7 + i] = q[i];
    d->qvel[6 + i] = qd[i];
    d->qacc[6 + i] = qdd[i];
  }
  // The water's forces at this state (kinematics and body velocities first), as generalized
  // forces: each body's world force and torque at its centre of mass through its Jacobian.
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_comVel(m, d);
  world.hydrodynamic_forces(d, Vec3::Zero(), Vec3::Zero(), false, ws_->xfrc.data());
  std::fill(ws_->qfrc.begin(), ws_->qfrc.end(), 0.0);
  for (int b = 1; b < m->nbody; ++b)
    mj_applyFT(m, d, &ws_->xfrc[6 * b], &ws_->xfrc[6 * b + 3], d->xipos + 3 * b, b, ws_->qfrc.data());
  mju_zero(d->xfrc_applied, 6 * m->nbody);
  mju_zero(d->qfrc_applied, m->nv);
  mj_inverse(m, d);

  ArmDynamics out;
  out.tau.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) out.tau[i] = d->qfrc_inverse[6 + i] - ws_->qfrc[6 + i];
  // The free joint's generalized force: world force, and torque in the body frame about its
  // origin (the rotational dofs are the body-frame angular velocity).
  const Eigen::Quaterniond quat(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]);
  const Mat3 R = quat.normalized().toRotationMatrix();
  Vec3 f, t;
  for (int i = 0; i < 3; ++i) {
    f[i] = d->qfrc_inverse[i] - ws_->qfrc[i];
    t[i] = d->qfrc_inverse[3 + i] - ws_->qfrc[3 + i];
  }
  out.vehicle_wrench_V.head<3>() = R.transpose() * f;
  out.vehicle_wrench_V.tail<3>() = t;
  return out;
}

ArmController::ArmController(const World& world, const ArmGains& gains) : gains_(gains), dynamics_(world) {
  if (!(gains.natural_frequency > 0.0) || !std::isfinite(gains.natural_frequency) || !(gains.damping_ratio > 0.0) ||
      !std::isfinite(gains.damping_ratio))
    throw InputError("arm controller: natural frequency and damping ratio must be finite and > 0");
}

ArmDynamics ArmController::update(const World& world, const ArmReference& ref) {
  const auto n = static_cast<Eigen::Index>(world.dof());
  if (ref.q.size() != n || ref.qd.size() != n || ref.qdd.size() != n || !ref.q.allFinite() || !ref.qd.allFinite() ||
      !ref.qdd.allFinite())
    throw InputError("arm controller: the reference needs " + std::to_string(n) + " finite q, qd, qdd");
  const double w = gains_.natural_frequency;
  const double kp = w * w, kd = 2.0 * gains_.damping_ratio * w;
  const Eigen::VectorXd q = world.q(), qd = world.qd();
  const Eigen::VectorXd qdd = ref.qdd + kp * (ref.q - q) + kd * (ref.qd - qd);
  ArmDynamics out = dynamics_.compute(world, q, qd, qdd);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double e = world.arm_model().joints[static_cast<std::size_t>(i)].effort;
    if (e > 0.0) out.tau[i] = std::clamp(out.tau[i], -e, e);
  }
  return out;
}

}  // namespace aimpath::sim
