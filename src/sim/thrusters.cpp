#include "aimpath/sim/thrusters.hpp"

#include <Eigen/QR>

#include <cmath>

#include "aimpath/core/error.hpp"

namespace aimpath::sim {

std::vector<Thruster> default_thrusters() {
  std::vector<Thruster> t;
  const double s = std::sqrt(0.5);
  // Horizontal: corners (±0.45, ±0.35, 0), axis (sx, −sy, 0)/√2: all four push forward for
  // surge, pairs for sway, the diagonals against each other for yaw.
  const double xs[] = {1, 1, -1, -1}, ys[] = {1, -1, 1, -1};
  const char* names_h[] = {"h_front_left", "h_front_right", "h_rear_left", "h_rear_right"};
  for (int i = 0; i < 4; ++i) {
    Thruster th;
    th.name = names_h[i];
    th.p_V = Vec3(0.45 * xs[i], 0.35 * ys[i], 0.0);
    th.d_V = Vec3(s * xs[i], -s * ys[i], 0.0);
    t.push_back(th);
  }
  const char* names_v[] = {"v_front_left", "v_front_right", "v_rear_left", "v_rear_right"};
  for (int i = 0; i < 4; ++i) {
    Thruster th;
    th.name = names_v[i];
    th.p_V = Vec3(0.35 * xs[i], 0.30 * ys[i], 0.0);
    th.d_V = Vec3::UnitZ();
    t.push_back(th);
  }
  return t;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> allocation_matrix(const std::vector<Thruster>& thrusters) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> B(6, static_cast<Eigen::Index>(thrusters.size()));
  for (std::size_t i = 0; i < thrusters.size(); ++i) {
    B.col(static_cast<Eigen::Index>(i)).head<3>() = thrusters[i].d_V;
    B.col(static_cast<Eigen::Index>(i)).tail<3>() = thrusters[i].p_V.cross(thrusters[i].d_V);
  }
  return B;
}

ThrustAllocator::ThrustAllocator(std::vector<Thruster> thrusters) : thrusters_(std::move(thrusters)) {
  if (thrusters_.empty()) throw InputError("thrusters: none given");
  for (const auto& t : thrusters_) {
    if (!t.p_V.allFinite() || !t.d_V.allFinite() || std::abs(t.d_V.norm() - 1.0) > 1e-9)
      throw InputError("thruster '" + t.name + "': position and unit direction must be finite");
    if (!(t.max_thrust > 0.0) || !std::isfinite(t.max_thrust))
      throw InputError("thruster '" + t.name + "': max thrust must be finite and > 0");
    if (!(t.time_constant > 0.0) || !std::isfinite(t.time_constant))
      throw InputError("thruster '" + t.name + "': time constant must be finite and > 0");
  }
  B_ = allocation_matrix(thrusters_);
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(B_);
  if (cod.rank() < 6)
    throw InputError("thrusters: the layout spans only " + std::to_string(cod.rank()) + " of 6 wrench directions");
  pinv_ = cod.pseudoInverse();
}

namespace {

enum class Bound { kFree, kLower, kUpper };

// min ||B_F f_F − rest||, minimum norm, over the free thrusters.
Eigen::VectorXd solve_free(const Eigen::Matrix<double, 6, Eigen::Dynamic>& B, const std::vector<Bound>& state,
                           const Eigen::VectorXd& f, const Vec6& tau, std::vector<Eigen::Index>& free) {
  free.clear();
  Vec6 rest = tau;
  for (Eigen::Index i = 0; i < B.cols(); ++i) {
    if (state[static_cast<std::size_t>(i)] == Bound::kFree)
      free.push_back(i);
    else
      rest -= B.col(i) * f[i];
  }
  if (free.empty()) return {};
  Eigen::MatrixXd Bf(6, static_cast<Eigen::Index>(free.size()));
  for (std::size_t k = 0; k < free.size(); ++k) Bf.col(static_cast<Eigen::Index>(k)) = B.col(free[k]);
  return Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(Bf).solve(rest);
}

}  // namespace

AllocationResult ThrustAllocator::allocate(const Vec6& tau) const {
  const Eigen::Index n = B_.cols();
  const auto limit = [&](Eigen::Index i) { return thrusters_[static_cast<std::size_t>(i)].max_thrust; };
  AllocationResult r;
  r.thrust = pinv_ * tau;
  bool inside = true;
  for (Eigen::Index i = 0; i < n; ++i) inside = inside && std::abs(r.thrust[i]) <= limit(i);
  if (inside) {
    r.achieved = B_ * r.thrust;
    return r;
  }
  r.saturated = true;
  std::vector<Bound> state(static_cast<std::size_t>(n), Bound::kFree);
  std::vector<Eigen::Index> free;
  // Redistribution: fix what exceeds its limit, solve the rest, until nothing exceeds.
  for (Eigen::Index pass = 0; pass < n; ++pass) {
    bool clamped = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (state[static_cast<std::size_t>(i)] == Bound::kFree && std::abs(r.thrust[i]) > limit(i)) {
        r.thrust[i] = std::copysign(limit(i), r.thrust[i]);
        state[static_cast<std::size_t>(i)] = r.thrust[i] > 0 ? Bound::kUpper : Bound::kLower;
        clamped = true;
      }
    }
    if (!clamped) break;
    const Eigen::VectorXd z = solve_free(B_, state, r.thrust, tau, free);
    for (std::size_t k = 0; k < free.size(); ++k) r.thrust[free[k]] = z[static_cast<Eigen::Index>(k)];
  }
  for (Eigen::Index i = 0; i < n; ++i) r.thrust[i] = std::clamp(r.thrust[i], -limit(i), limit(i));

  // Active set from this feasible point: release a bound whose multiplier has the wrong
  // sign, solve the free set, step toward its solution until a bound blocks.
  constexpr double kTolerance = 1e-9;  // N·(wrench): gradients below this are optimal
  for (int iteration = 0; iteration < 8 * static_cast<int>(n); ++iteration) {
    const Eigen::VectorXd z = solve_free(B_, state, r.thrust, tau, free);
    double alpha = 1.0;
    Eigen::Index blocking = -1;
    for (std::size_t k = 0; k < free.size(); ++k) {
      const Eigen::Index i = free[k];
      const double target = z[static_cast<Eigen::Index>(k)], now = r.thrust[i];
      if (std::abs(target) > limit(i) + 1e-12) {
        const double bound = std::copysign(limit(i), target);
        const double a = (bound - now) / (target - now);
        if (a < alpha) {
          alpha = std::max(a, 0.0);
          blocking = i;
        }
      }
    }
    for (std::size_t k = 0; k < free.size(); ++k)
      r.thrust[free[k]] += alpha * (z[static_cast<Eigen::Index>(k)] - r.thrust[free[k]]);
    if (blocking >= 0) {
      r.thrust[blocking] = std::copysign(limit(blocking), r.thrust[blocking]);
      state[static_cast<std::size_t>(blocking)] = r.thrust[blocking] > 0 ? Bound::kUpper : Bound::kLower;
      continue;
    }
    // The free set is optimal; is every bound still wanted? g = Bᵀ(B f − τ).
    const Eigen::VectorXd g = B_.transpose() * (B_ * r.thrust - tau);
    Eigen::Index release = -1;
    double worst = kTolerance;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Bound b = state[static_cast<std::size_t>(i)];
      const double wrong = b == Bound::kUpper ? g[i] : b == Bound::kLower ? -g[i] : 0.0;
      if (wrong > worst) {
        worst = wrong;
        release = i;
      }
    }
    if (release < 0) break;
    state[static_cast<std::size_t>(release)] = Bound::kFree;
  }
  for (Eigen::Index i = 0; i < n; ++i) r.thrust[i] = std::clamp(r.thrust[i], -limit(i), limit(i));
  r.achieved = B_ * r.thrust;
  return r;
}

}  // namespace aimpath::sim
