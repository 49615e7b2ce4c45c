// Where the vehicle should hover, against independent checks: the moved trajectory is the
// moved mount (the same joints by IK either way), the manipulability is the smallest
// singular value of a task Jacobian built by finite differences of FK, and a pass out of
// reach gets a move from which IK follows every point with both margins, verified here
// by solving again and measuring the margins at every point.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "aimpath/arm/ik.hpp"
#include "aimpath/arm/kinematics.hpp"
#include "aimpath/arm/place.hpp"
#include "aimpath/arm/reach.hpp"
#include "aimpath/core/error.hpp"

namespace aimpath::arm {
namespace {

path::Trajectory bottom_line(Vec3 from, Vec3 to, int n = 40) {
  path::Trajectory t;
  for (int i = 0; i <= n; ++i) {
    path::TrajectoryPoint p;
    p.p = from + (to - from) * (double(i) / n);
    p.a = Vec3(0, 0, -1);
    p.n = (to - from).normalized();
    p.o = p.a.cross(p.n);
    t.points.push_back(p);
  }
  t.targets = {from, to};
  return t;
}

std::string describe(const PlaceResult& r) {
  return "move " + std::to_string(r.move_xyz.x()) + " " + std::to_string(r.move_xyz.y()) + " " +
         std::to_string(r.move_xyz.z()) + " yaw " + std::to_string(r.move_yaw) + ": reachable " +
         std::to_string(r.reach.reachable) + ", standoff " + std::to_string(r.standoff_reached) + ", manipulability " +
         std::to_string(r.min_manipulability) + ", limit margin " + std::to_string(r.min_limit_margin);
}

Iso3 move(double x, double y, double z, double yaw_deg) {
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(x, y, z);
  X.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitZ()).toRotationMatrix();
  return X;
}

TEST(PlaceTest, TheMovedTrajectoryIsTheMovedMount) {
  const path::Trajectory line = bottom_line(Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45));
  const Iso3 X_VVm = move(0.12, -0.05, 0.08, 7.0);
  const path::Trajectory moved = moved_trajectory(line, X_VVm);
  // The moved vehicle sees the points X_VmV·p.
  EXPECT_LT((X_VVm * moved.points[3].p - line.points[3].p).norm(), 1e-12);
  EXPECT_LT((X_VVm.linear() * moved.points[3].a - line.points[3].a).norm(), 1e-12);
  EXPECT_LT((X_VVm * moved.targets[1] - line.targets[1]).norm(), 1e-12);
  const ReachReport a = check_reach(paper_arm(), default_mount(), moved);
  const ReachReport b = check_reach(paper_arm(), X_VVm * default_mount(), line);
  ASSERT_EQ(a.points.size(), b.points.size());
  EXPECT_EQ(a.reachable, b.reachable);
  for (std::size_t i = 0; i < a.points.size(); ++i)
    EXPECT_LT((a.points[i].q - b.points[i].q).cwiseAbs().maxCoeff(), 1e-6) << i;
}

TEST(PlaceTest, ManipulabilityIsTheTaskJacobiansSmallestSingularValue) {
  const ArmModel& m = paper_arm();
  const Iso3 X_VB = default_mount();
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(m.dof());
    for (std::size_t j = 0; j < m.dof(); ++j) {
      std::uniform_real_distribution<double> d(m.joints[j].lower + 0.2, m.joints[j].upper - 0.2);
      q[static_cast<Eigen::Index>(j)] = d(rng);
    }
    // Finite differences of FK: the tool point, and the turn of the frame projected on n, o.
    const Iso3 X = forward_kinematics(m, X_VB, q);
    const double h = 1e-6;
    Eigen::MatrixXd T(5, m.dof());
    for (std::size_t j = 0; j < m.dof(); ++j) {
      Eigen::VectorXd qp = q, qm = q;
      qp[static_cast<Eigen::Index>(j)] += h;
      qm[static_cast<Eigen::Index>(j)] -= h;
      const Iso3 Xp = forward_kinematics(m, X_VB, qp), Xm = forward_kinematics(m, X_VB, qm);
      T.block<3, 1>(0, static_cast<Eigen::Index>(j)) = (Xp.translation() - Xm.translation()) / (2 * h);
      const Eigen::AngleAxisd turn(Xp.linear() * Xm.linear().transpose());
      const Vec3 w = turn.axis() * turn.angle() / (2 * h);
      T(3, static_cast<Eigen::Index>(j)) = w.dot(X.linear().col(0));
      T(4, static_cast<Eigen::Index>(j)) = w.dot(X.linear().col(1));
    }
    const double expected = Eigen::JacobiSVD<Eigen::MatrixXd>(T).singularValues()[4];
    EXPECT_NEAR(manipulability(m, X_VB, q), expected, 1e-6) << trial;
  }
  // Stretched out straight (q = 0: shoulder and elbow in line): singular.
  EXPECT_LT(manipulability(m, X_VB, Eigen::VectorXd::Zero(5)), 1e-9);
}

// Follows the points by IK as the joint trajectory does and measures both margins.
struct Followed {
  std::size_t solved = 0;
  double manip = 1e9, limit = 1e9;
};
Followed follow(const Iso3& X_VB, const path::Trajectory& t, double standoff) {
  const ArmModel& m = paper_arm();
  std::vector<IkTarget> targets;
  targets.push_back({t.points.front().p - standoff * t.points.front().a, t.points.front().a, t.points.front().n});
  for (const auto& p : t.points) targets.push_back({p.p, p.a, p.n});
  targets.push_back({t.points.back().p - standoff * t.points.back().a, t.points.back().a, t.points.back().n});
  Followed f;
  Eigen::VectorXd q;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const IkSolution s = i == 0 ? solve_ik_global(m, X_VB, targets[i], home(m)) : solve_ik(m, X_VB, targets[i], q);
    q = s.q;
    if (s.status != IkStatus::kSolved) continue;
    ++f.solved;
    f.manip = std::min(f.manip, manipulability(m, X_VB, q));
    for (std::size_t j = 0; j < m.dof(); ++j)
      f.limit = std::min({f.limit, q[static_cast<Eigen::Index>(j)] - m.joints[j].lower,
                          m.joints[j].upper - q[static_cast<Eigen::Index>(j)]});
  }
  return f;
}

TEST(PlaceTest, APassOutOfReachGetsAMoveFromWhichEveryPointIsReachedWithMargins) {
  // 1.35–1.45 m ahead: beyond the arm's reach from the default mount (≈ 1.1 m).
  const path::Trajectory line = bottom_line(Vec3(1.35, -0.1, -1.45), Vec3(1.45, 0.1, -1.45));
  PlaceOptions o;
  o.bounds = PlaceBounds{0.6, 0.3, 0.2, 15.0 * M_PI / 180.0};
  const PlaceResult r = find_place(paper_arm(), default_mount(), line, o);
  EXPECT_EQ(r.reachable_before, 0u);
  ASSERT_TRUE(r.found) << describe(r);
  EXPECT_EQ(r.reach.reachable, line.points.size());
  EXPECT_TRUE(r.standoff_reached);
  EXPECT_GT(r.move_xyz.x(), 0.1);  // forward, towards the pass
  const Vec3 bound(0.6, 0.3, 0.2);
  for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(r.move_xyz[k]), bound[k] + 1e-12);
  EXPECT_LE(std::abs(r.move_yaw), o.bounds.yaw + 1e-12);
  // Independently: from the moved vehicle every point and both standoff points follow by IK,
  // with the margins met.
  const Followed f = follow(default_mount(), moved_trajectory(line, r.X_VVm), o.standoff);
  EXPECT_EQ(f.solved, line.points.size() + 2);
  EXPECT_GE(f.manip, o.min_manipulability);
  EXPECT_GE(f.limit, o.limit_margin);
  EXPECT_NEAR(f.manip, r.min_manipulability, 1e-9);
  // Deterministic.
  const PlaceResult again = find_place(paper_arm(), default_mount(), line, o);
  EXPECT_EQ(again.move_xyz, r.move_xyz);
  EXPECT_EQ(again.move_yaw, r.move_yaw);
}

TEST(PlaceTest, TheCollisionHookKeepsTheMoveOutOfWhatItRefuses) {
  const path::Trajectory line = bottom_line(Vec3(1.35, -0.1, -1.45), Vec3(1.45, 0.1, -1.45));
  PlaceOptions o;
  o.bounds = PlaceBounds{0.6, 0.3, 0.2, 15.0 * M_PI / 180.0};
  // A wall: any pose with the vehicle moved less than 0.1 m to the left touches it.
  std::size_t calls = 0;
  o.collision_free = [&](const Iso3& X_VVm, const Eigen::VectorXd& q, long) {
    ++calls;
    EXPECT_EQ(q.size(), 5);
    return X_VVm.translation().y() >= 0.1;
  };
  const PlaceResult r = find_place(paper_arm(), default_mount(), line, o);
  EXPECT_GT(calls, 0u);
  EXPECT_TRUE(r.collisions_checked);
  ASSERT_TRUE(r.found) << describe(r);
  EXPECT_GE(r.move_xyz.y(), 0.1);
}

// The whole motion's check is asked of the search's pick first, then of the next poses
// meeting every point-wise margin, each once, at most kPlaceMaxVerified of them: a check
// refusing every pose within 5 cm of where the search's pick is gets a pose farther off
// that meets the margins (verified here by following the points again); a check refusing
// all gets found false, the first pose's verdict and kPlaceMaxVerified poses asked.
TEST(PlaceTest, TheWholeMotionsCheckFallsBackToTheNextPoseMeetingEveryMargin) {
  const path::Trajectory line = bottom_line(Vec3(1.35, -0.1, -1.45), Vec3(1.45, 0.1, -1.45));
  PlaceOptions o;
  o.bounds = PlaceBounds{0.6, 0.3, 0.2, 15.0 * M_PI / 180.0};
  const PlaceResult pick = find_place(paper_arm(), default_mount(), line, o);
  ASSERT_TRUE(pick.found);
  EXPECT_FALSE(pick.verified);
  EXPECT_EQ(pick.verified_candidates, 0u);

  std::vector<Iso3> asked;
  o.verify = [&](const Iso3& X_VVm) -> std::string {
    asked.push_back(X_VVm);
    return (X_VVm.translation() - pick.X_VVm.translation()).norm() < 0.05 ? "too close to the pick" : "";
  };
  const PlaceResult r = find_place(paper_arm(), default_mount(), line, o);
  ASSERT_FALSE(asked.empty());
  EXPECT_LT((asked.front().translation() - pick.X_VVm.translation()).norm(), 1e-12);  // the pick first
  EXPECT_EQ(r.verified_candidates, asked.size());
  ASSERT_TRUE(r.found) << describe(r) << ", " << asked.size() << " asked";
  EXPECT_TRUE(r.verified);
  EXPECT_TRUE(r.verification.empty());
  EXPECT_GE((r.X_VVm.translation() - pick.X_VVm.translation()).norm(), 0.05);
  EXPECT_LT((asked.back().translation() - r.X_VVm.translation()).norm(), 1e-12);  // the last asked is the answer
  for (std::size_t i = 0; i < asked.size(); ++i)
    for (std::size_t j = i + 1; j < asked.size(); ++j) EXPECT_FALSE(asked[i].isApprox(asked[j], 1e-12)) << i << " " << j;
  const Followed f = follow(default_mount(), moved_trajectory(line, r.X_VVm), o.standoff);
  EXPECT_EQ(f.solved, line.points.size() + 2);
  EXPECT_GE(f.manip, o.min_manipulability);
  EXPECT_GE(f.limit, o.limit_margin);

  asked.clear();
  o.verify = [&](const Iso3& X_VVm) -> std::string {
    asked.push_back(X_VVm);
    return "refused " + std::to_string(asked.size());
  };
  const PlaceResult none = find_place(paper_arm(), default_mount(), line, o);
  EXPECT_FALSE(none.found);
  EXPECT_FALSE(none.verified);
  EXPECT_EQ(asked.size(), kPlaceMaxVerified);
  EXPECT_EQ(none.verified_candidates, kPlaceMaxVerified);
  EXPECT_EQ(none.verification, "refused 1");
  EXPECT_EQ(none.move_xyz, pick.move_xyz);  // the best pose is reported
}

TEST(PlaceTest, BadOptionsAreInputErrors) {
  const path::Trajectory line = bottom_line(Vec3(0.7, -0.2, -1.45), Vec3(0.9, 0.2, -1.45));
  PlaceOptions o;
  o.bounds.x = -1.0;
  EXPECT_THROW(find_place(paper_arm(), default_mount(), line, o), InputError);
  o = PlaceOptions{};
  o.min_manipulability = NAN;
  EXPECT_THROW(find_place(paper_arm(), default_mount(), line, o), InputError);
  EXPECT_THROW(find_place(paper_arm(), default_mount(), path::Trajectory{}, PlaceOptions{}), InputError);
}

}  // namespace
}  // namespace aimpath::arm
