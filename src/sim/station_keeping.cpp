#include "aimpath/sim/station_keeping.hpp"

#include <Eigen/Geometry>

#include <cmath>

#include "aimpath/core/error.hpp"

namespace aimpath::sim {

StationKeeping::StationKeeping(const World& world, const StationKeepingGains& g) : gains_(g) {
  for (double v : {g.linear_bandwidth, g.angular_bandwidth, g.integral_limit})
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError("station keeping: gains must be finite and > 0");
  const Vec6 M = world.vehicle_effective_inertia();
  for (int i = 0; i < 6; ++i) {
    const double w = i < 3 ? g.linear_bandwidth : g.angular_bandwidth;
    kp_[i] = 3.0 * w * w * M[i];
    kd_[i] = 3.0 * w * M[i];
    ki_[i] = w * w * w * M[i];
  }
  // What the thrusters can give along each axis alone: Σ |B_ij| f_max,j.
  const auto& B = world.allocator().matrix();
  const auto& t = world.allocator().thrusters();
  for (int i = 0; i < 6; ++i) {
    double capacity = 0.0;
    for (Eigen::Index j = 0; j < B.cols(); ++j) capacity += std::abs(B(i, j)) * t[static_cast<std::size_t>(j)].max_thrust;
    integral_max_[i] = g.integral_limit * capacity / ki_[i];
  }
}

StationKeepingOutput StationKeeping::update(const World& world, const Iso3& X_WD, const Vec6& ff, double dt) {
  return update(world, world.X_WV(), X_WD, ff, dt);
}

StationKeepingOutput StationKeeping::update(const World& world, const Iso3& X, const Iso3& X_WD, const Vec6& ff,
                                            double dt) {
  const Mat3 R = X.linear();
  const Vec6 nu = world.nu_V();
  const Vec3 e_p_W = X_WD.translation() - X.translation();
  const Eigen::AngleAxisd e_R(R.transpose() * X_WD.linear());
  const Vec3 e_R_V = e_R.angle() * e_R.axis();

  Vec6 wrench;
  const Vec3 i_p_V = R.transpose() * integral_.head<3>();
  wrench.head<3>() = kp_.head<3>().cwiseProduct(R.transpose() * e_p_W) + ki_.head<3>().cwiseProduct(i_p_V) -
                     kd_.head<3>().cwiseProduct(nu.head<3>());
  wrench.tail<3>() = kp_.tail<3>().cwiseProduct(e_R_V) + ki_.tail<3>().cwiseProduct(integral_.tail<3>()) -
                     kd_.tail<3>().cwiseProduct(nu.tail<3>());
  wrench += ff;

  StationKeepingOutput out;
  const AllocationResult a = world.allocate(wrench);
  out.thrust_command = a.thrust;
  out.wrench_V = wrench;
  out.achieved_V = a.achieved;
  if (!a.saturated) {
    integral_.head<3>() += e_p_W * dt;
    integral_.tail<3>() += e_R_V * dt;
    // The position integral is kept in the world (the current is fixed there); its limit is
    // per vehicle axis, applied here per world axis (the vehicle holds its heading).
    integral_ = integral_.cwiseMax(-integral_max_).cwiseMin(integral_max_);
  }
  return out;
}

}  // namespace aimpath::sim
