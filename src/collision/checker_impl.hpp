// The Checker's FCL objects and the per-pair queries the motion check walks. Private to the
// collision stage.
#pragma once

#include <fcl/fcl.h>

#include <memory>
#include <vector>

#include "aimpath/collision/checker.hpp"
#include "capsule_bvh.hpp"

namespace aimpath::collision {

struct Checker::Impl {
  arm::ArmModel model;
  Iso3 X_VB = Iso3::Identity();
  double clearance = 0.02;
  struct Shape {
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    std::vector<double> weight;  // per joint: how far a point of the shape moves per unit Δq_j
    // Against the surface the shape is bounded by a capsule: the segment a_S–b_S (shape
    // frame) grown by radius.
    Vec3 a_S = Vec3::Zero(), b_S = Vec3::Zero();
    double radius = 0.0;
  };
  std::vector<Shape> shapes;  // parallel to model.collision
  enum ObstacleKind { kHull = 0, kSurface = 1 };
  std::shared_ptr<fcl::CollisionGeometryd> hull;  // null when absent
  fcl::Transform3d X_V_hull;                      // the hull box's pose; identity for a mesh
  std::unique_ptr<detail::CapsuleBvh> surface;    // null when absent
  bool present(int o) const { return o == kHull ? hull != nullptr : surface != nullptr; }

  /// Whether the phase checks shape s against obstacle o.
  bool checks(std::size_t s, int o, Phase phase) const;
  /// The frame of each body at q: index 0 = B, i + 1 = after joint i.
  void body_frames(const Eigen::VectorXd& q, std::vector<Iso3>& frames) const;
  /// The pose of shape s in V given the body frames.
  Iso3 shape_pose(std::size_t s, const std::vector<Iso3>& frames) const;
  /// Distance of shape s at pose X_VS to obstacle o (0 when touching or penetrating); to the
  /// surface at most cap (the search stops there).
  double distance(std::size_t s, const Iso3& X_VS, int o, double cap = 1e300) const;
  /// Whether every pair the phase checks keeps the margin at q (stops at the first that does not).
  bool clear(const Eigen::VectorXd& q, Phase phase) const;
  /// How far any point of shape s moves from q_a to q_b (a bound).
  double shape_motion(std::size_t s, const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b) const;
};

const char* obstacle_name(int o);

}  // namespace aimpath::collision

namespace aimpath::collision {

/// Walks a sequence of states, computing a pair's exact distance only where its lower bound
/// (the last exact distance less how far its shape has moved since) is below skip_below.
class Walker {
 public:
  explicit Walker(const Checker::Impl& m);
  struct Step {
    double distance = 1e300;  // the smallest exact distance computed at this state
    int shape = -1, obstacle = -1;
    std::size_t queries = 0;
  };
  Step step(const Eigen::VectorXd& q, Phase phase, double skip_below);

 private:
  const Checker::Impl& m_;
  std::vector<double> last_d_, moved_;  // per pair (shape × 2 + obstacle)
  std::vector<bool> known_;
  Eigen::VectorXd prev_q_;
  std::vector<Iso3> frames_;
};

}  // namespace aimpath::collision
