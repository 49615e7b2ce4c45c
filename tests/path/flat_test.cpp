#include "aimpath/path/flat.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "aimpath/core/error.hpp"

namespace aimpath::path {
namespace {

constexpr double kOnPlane = 1e-12;  // |m·p − d| for points of O(10) m: rounding only
constexpr double kFrame = 1e-12;

Plane tilted() { return Plane{Vec3(0.1, -0.2, -1.0).normalized(), 7.5}; }

void expect_frames(const Plane& plane, const Trajectory& t) {
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    const auto& pt = t.points[k];
    EXPECT_LT(std::abs(plane.signed_distance(pt.p)), kOnPlane) << k;
    EXPECT_LT((pt.a - plane.m).norm(), kFrame) << k;
    EXPECT_NEAR(pt.n.norm(), 1.0, kFrame);
    EXPECT_NEAR(pt.n.dot(pt.a), 0.0, kFrame);
    EXPECT_LT((pt.o - pt.a.cross(pt.n)).norm(), kFrame);
    Mat3 R;
    R << pt.n, pt.o, pt.a;
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), kFrame);
    EXPECT_NEAR(R.determinant(), 1.0, kFrame);
    const int i = pt.segment;
    const Vec3 chord = (t.targets[i + 1] - t.targets[i]).normalized();
    EXPECT_LT((pt.n - chord).norm(), kFrame) << k;  // n ∥ A_iA_{i+1}
  }
}

TEST(Flat, ThroughProjectedTargets) {
  const Plane plane = tilted();
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<Vec3> targets;
  for (int k = 0; k < 5; ++k) targets.emplace_back(u(rng), u(rng), -7.0 + u(rng));  // off plane
  const Trajectory t = plan_flat(plane, targets);
  EXPECT_EQ(t.mode, Mode::kFlat);
  ASSERT_EQ(t.points.size(), targets.size());
  ASSERT_EQ(t.targets.size(), targets.size());
  for (std::size_t k = 0; k < targets.size(); ++k) {
    // the orthogonal projection: on the plane, displaced along m only
    EXPECT_LT(std::abs(plane.signed_distance(t.targets[k])), kOnPlane);
    EXPECT_LT((t.targets[k] - targets[k]).cross(plane.m).norm(), 1e-12);
    EXPECT_EQ(t.points[k].p, t.targets[k]);
  }
  expect_frames(plane, t);
  EXPECT_EQ(t.points.back().segment, 3);
  double s = 0.0;
  for (std::size_t k = 1; k < t.points.size(); ++k) {
    s += (t.points[k].p - t.points[k - 1].p).norm();
    EXPECT_NEAR(t.points[k].s, s, 1e-12);
    EXPECT_EQ(t.points[k].segment, std::min<int>(static_cast<int>(k), 3));
  }
}

TEST(Flat, DensifiedKeepsEndsExactly) {
  const Plane plane = tilted();
  std::vector<Vec3> targets{{0, 0, -7.5}, {1.0, 0.0, -7.4}, {1.0, 2.05, -7.6}};
  const double step = 0.25;
  const Trajectory t = plan_flat(plane, targets, {step});
  expect_frames(plane, t);
  std::size_t next_target = 0;
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    if (next_target < t.targets.size() && t.points[k].p == t.targets[next_target]) ++next_target;
    if (k == 0) continue;
    const double gap = (t.points[k].p - t.points[k - 1].p).norm();
    EXPECT_LE(gap, step + 1e-12);
    EXPECT_GT(gap, 1e-9);  // no duplicates
  }
  EXPECT_EQ(next_target, t.targets.size());  // every target appears, exactly, in order
  // expected counts: ceil(L / step) intervals per segment
  const double l0 = (t.targets[1] - t.targets[0]).norm();
  const double l1 = (t.targets[2] - t.targets[1]).norm();
  EXPECT_EQ(t.points.size(),
            static_cast<std::size_t>(std::ceil(l0 / step) + std::ceil(l1 / step)) + 1);
}

TEST(Flat, RejectsBadInput) {
  const Plane plane = tilted();
  const std::vector<Vec3> one{{0, 0, -7}};
  EXPECT_THROW(plan_flat(plane, one), InputError);
  std::vector<Vec3> two{{0, 0, -7}, {1, 0, -7}};
  EXPECT_THROW(plan_flat(plane, two, {-0.1}), InputError);
  EXPECT_THROW(plan_flat(plane, two, {NAN}), InputError);
  EXPECT_THROW(plan_flat(Plane{Vec3(0, 0, -2), 1.0}, two), InputError);
  two[1] = Vec3(0, NAN, 0);
  EXPECT_THROW(plan_flat(plane, two), InputError);
  // the second and third targets differ only along m: they coincide on the plane
  std::vector<Vec3> same{{0, 0, -7}, {1, 0, -7}, Vec3(1, 0, -7) + 0.3 * plane.m};
  try {
    plan_flat(plane, same);
    ADD_FAILURE() << "no exception";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("segment 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aimpath::path
