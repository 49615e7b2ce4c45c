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
  double self_clearance = 0.005;
  struct Shape {
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    std::vector<double> weight;  // per joint: how far a point of the shape moves per unit Δq_j
    // Against the surface the shape is bounded by a capsule: the segment a_S–b_S (shape
    // frame) grown by radius.
    Vec3 a_S = Vec3::Zero(), b_S = Vec3::Zero();
    double radius = 0.0;
  };
  std::vector<Shape> shapes;  // parallel to model.collision
  std::vector<std::pair<std::size_t, std::size_t>> self_pairs;  // (a, b): pair_rule kChecked, a nearer the base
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
  /// Exact distance between shapes a and b at poses X_VA, X_VB (0 when touching or penetrating).
  double self_distance(std::size_t a, const Iso3& X_VA, std::size_t b, const Iso3& X_VB) const;
  /// A lower bound on it, cheap: the distance between the shapes' bounding capsules.
  double self_lower_bound(std::size_t a, const Iso3& X_VA, std::size_t b, const Iso3& X_VB) const;
  /// Whether every pair the phase checks keeps its margin at q (stops at the first that does not).
  bool clear(const Eigen::VectorXd& q, Phase phase) const;
  /// How far any point of shape s moves from q_a to q_b (a bound).
  double shape_motion(std::size_t s, const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b) const;
  /// How far any point of shape b moves relative to the body of shape a (a bound: the joints
  /// after a's body only).
  double relative_motion(std::size_t a, std::size_t b, const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b) const;
};

const char* obstacle_name(int o);

}  // namespace aimpath::collision

namespace aimpath::collision {

/// Walks a sequence of states, computing a pair's exact distance only where its lower bound
/// (the last exact distance less how far its shape has moved since, for two links how far
/// one moved relative to the other) is below skip_below (obstacle pairs) or self_skip_below
/// (pairs of links).
class Walker {
 public:
  explicit Walker(const Checker::Impl& m);
  struct Step {
    double distance = 1e300;       // the smallest exact obstacle distance computed at this state
    double self_distance = 1e300;  // the smallest exact distance between two links computed
    bool hit = false;              // some pair computed is closer than its margin
    std::size_t queries = 0;
  };
  Step step(const Eigen::VectorXd& q, Phase phase, double skip_below, double self_skip_below);

 private:
  const Checker::Impl& m_;
  // Per pair: shape × 2 + obstacle, then 2 × shapes + the index into self_pairs.
  std::vector<double> last_d_, moved_;
  std::vector<bool> known_;
  Eigen::VectorXd prev_q_;
  std::vector<Iso3> frames_;
};

}  // namespace aimpath::collision
