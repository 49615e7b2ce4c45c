// Thrust allocation: exact inside the limits, within the limits outside them and no
// worse than clamping the pseudo-inverse; the default layout's authority.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <random>

#include "aimpath/core/error.hpp"
#include "aimpath/sim/thrusters.hpp"

namespace aimpath::sim {
namespace {

TEST(Thrusters, DefaultLayoutSpansAllSixDirections) {
  const ThrustAllocator alloc(default_thrusters());
  EXPECT_EQ(alloc.thrusters().size(), 8u);
  // Surge from the four horizontal thrusters at 45°: 4 · 80 · cos 45° = 226 N.
  Vec6 surge = Vec6::Zero();
  surge[0] = 200.0;
  const AllocationResult r = alloc.allocate(surge);
  EXPECT_FALSE(r.saturated);
  EXPECT_LT((r.achieved - surge).norm(), 1e-9);
}

TEST(Thrusters, FeasibleWrenchesAreExact) {
  const ThrustAllocator alloc(default_thrusters());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 100; ++k) {
    Vec6 tau;
    for (int i = 0; i < 6; ++i) tau[i] = u(rng) * (i < 3 ? 40.0 : 10.0);
    const AllocationResult r = alloc.allocate(tau);
    EXPECT_LT((r.achieved - tau).norm(), 1e-9);
  }
}

// The reference: projected gradient on ||B f − τ||² over the box, many small steps
// (slow, simple, converges to the box-constrained optimum).
Eigen::VectorXd projected_gradient(const Eigen::Matrix<double, 6, Eigen::Dynamic>& B, const Vec6& tau, double max) {
  const Eigen::MatrixXd H = B.transpose() * B;
  const double step = 1.0 / H.operatorNorm();
  Eigen::VectorXd f = Eigen::VectorXd::Zero(B.cols());
  for (int k = 0; k < 20000; ++k) f = (f - step * (H * f - B.transpose() * tau)).cwiseMax(-max).cwiseMin(max);
  return f;
}

TEST(Thrusters, SaturationGivesTheBoxConstrainedOptimum) {
  const ThrustAllocator alloc(default_thrusters());
  const auto& B = alloc.matrix();
  const Eigen::MatrixXd pinv = Eigen::MatrixXd(B).completeOrthogonalDecomposition().pseudoInverse();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int saturated = 0;
  for (int k = 0; k < 50; ++k) {
    Vec6 tau;
    for (int i = 0; i < 6; ++i) tau[i] = u(rng) * (i < 3 ? 300.0 : 80.0);
    const AllocationResult r = alloc.allocate(tau);
    for (int i = 0; i < 8; ++i) EXPECT_LE(std::abs(r.thrust[i]), 80.0);
    const Eigen::VectorXd ref = projected_gradient(B, tau, 80.0);
    // The optimum's residual is unique; the reference reaches it to ~1e-6 N.
    EXPECT_NEAR((r.achieved - tau).norm(), (B * ref - tau).norm(), 1e-6);
    const Eigen::VectorXd clamped = (pinv * tau).cwiseMax(-80.0).cwiseMin(80.0);
    EXPECT_LE((r.achieved - tau).norm(), (B * clamped - tau).norm() + 1e-9);
    saturated += r.saturated;
  }
  EXPECT_GT(saturated, 25);  // the case was exercised
}

TEST(Thrusters, BadLayoutsAreRefused) {
  EXPECT_THROW(ThrustAllocator({}), InputError);
  auto t = default_thrusters();
  t.resize(5);
  EXPECT_THROW(ThrustAllocator{t}, InputError);  // rank 5
  t = default_thrusters();
  t[0].d_V = Vec3(1, 1, 0);
  EXPECT_THROW(ThrustAllocator{t}, InputError);
  t = default_thrusters();
  t[2].max_thrust = 0.0;
  EXPECT_THROW(ThrustAllocator{t}, InputError);
}

}  // namespace
}  // namespace aimpath::sim
