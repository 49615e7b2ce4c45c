#include "aimpath/path/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "aimpath/core/error.hpp"

namespace aimpath::path {
namespace {

constexpr double kTol = 1e-12;  // rounding of a few products of O(1) numbers

Trajectory make(std::initializer_list<Vec3> ps, const Vec3& a) {
  Trajectory t;
  for (const Vec3& p : ps) {
    TrajectoryPoint pt;
    pt.p = p;
    pt.a = a;
    t.points.push_back(pt);
  }
  return t;
}

TEST(Trajectory, ModeNamesRoundTrip) {
  for (Mode m : {Mode::kFlat, Mode::kTransect, Mode::kTemplate}) {
    EXPECT_EQ(mode_from_string(to_string(m)), m);
  }
  EXPECT_FALSE(mode_from_string("Flat"));
  EXPECT_FALSE(mode_from_string(""));
}

TEST(Trajectory, CompleteFramesProjectsTravelOrthogonalToA) {
  const Vec3 a = Vec3(0.0, 0.0, -1.0);
  Trajectory t = make({{0, 0, 0}, {1, 0, 1}, {1, 0, 1}, {1, 2, 1}}, a);
  complete_frames(t);
  EXPECT_LT((t.points[0].n - Vec3::UnitX()).norm(), kTol);  // z part removed
  EXPECT_LT((t.points[1].n - Vec3::UnitX()).norm(), kTol);  // repeated point: keeps previous
  EXPECT_LT((t.points[2].n - Vec3::UnitY()).norm(), kTol);
  EXPECT_LT((t.points[3].n - Vec3::UnitY()).norm(), kTol);  // last keeps previous
  for (const auto& pt : t.points) {
    EXPECT_LT((pt.o - pt.a.cross(pt.n)).norm(), kTol);
    EXPECT_NEAR(pt.n.dot(pt.a), 0.0, kTol);
  }
  EXPECT_NEAR(t.points[1].s, std::sqrt(2.0), kTol);
  EXPECT_NEAR(t.points[2].s, std::sqrt(2.0), kTol);
  EXPECT_NEAR(t.points[3].s, std::sqrt(2.0) + 2.0, kTol);
}

TEST(Trajectory, LeadingRepeatsTakeTheNextDirection) {
  Trajectory t = make({{0, 0, 0}, {0, 0, 0}, {0, 3, 0}}, Vec3::UnitZ());
  complete_frames(t);
  EXPECT_LT((t.points[0].n - Vec3::UnitY()).norm(), kTol);
}

TEST(Trajectory, CompleteFramesRejectsBadInput) {
  Trajectory t = make({{0, 0, 0}, {1, 0, 0}}, Vec3(0, 0, 2));
  EXPECT_THROW(complete_frames(t), ProcessingError);
  t = make({{0, 0, 0}, {0, 0, 0}}, Vec3::UnitZ());
  EXPECT_THROW(complete_frames(t), ProcessingError);
  t = make({{0, 0, 0}}, Vec3::UnitZ());
  EXPECT_NO_THROW(complete_frames(t));
  EXPECT_NEAR(t.points[0].n.norm(), 1.0, kTol);
  EXPECT_NEAR(t.points[0].n.dot(t.points[0].a), 0.0, kTol);
  EXPECT_THROW(complete_frames(t, 0, 2), InputError);
}

TEST(Trajectory, StandoffMovesEveryPointAlongMinusA) {
  Trajectory t = make({{0, 0, 0}, {1, 0, 0}, {2, 0, 1}}, Vec3::UnitZ());
  t.points[2].a = Vec3(-1, 0, 1).normalized();
  const Trajectory before = t;
  apply_standoff(t, 0.25);
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    EXPECT_LT((t.points[i].p - (before.points[i].p - 0.25 * before.points[i].a)).norm(), kTol);
    EXPECT_EQ(t.points[i].a, before.points[i].a);
  }
  EXPECT_NEAR(t.points[2].s, 1.0 + (t.points[2].p - t.points[1].p).norm(), kTol);
  EXPECT_THROW(apply_standoff(t, NAN), InputError);
  EXPECT_THROW(apply_standoff(t, INFINITY), InputError);
}

}  // namespace
}  // namespace aimpath::path
