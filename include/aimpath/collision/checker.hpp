// Collisions of the arm's links with the vehicle's hull, the scanned surface and each other:
// for joint positions q, whether any link comes closer than its margin to any of them, which
// link and what, and the smallest clearance (distance). The links are their URDF
// <collision> shapes (arm::CollisionShape). Against the hull (a box, or a small mesh) and
// against each other the shapes are exact, by FCL 0.7 (GJK, what MoveIt uses). Against the
// scan each shape is bounded by a capsule (a sphere is itself; a cylinder the capsule on its
// axis with its radius; a box the capsule along its longest side through its corners; a mesh
// its bounding sphere), its distance to the triangles exact, in a box tree of the scan built
// once (FCL's mesh distance takes ~30 ms a query on 1M triangles, this ~10 µs).
//
// The rules (docs/safety.md): every link shape keeps `clearance` from the hull and the
// surface in every phase, except that the tool link's shapes (the tool tip,
// CollisionShape::tool) may touch the surface while the tool works it (the approach, path
// and retreat phases). Shapes on the base (body −1) are bolted to the vehicle and are not
// checked against the hull. Two links keep `self_clearance` from each other in every phase,
// except the pairs collision::pair_rule (self_collision.hpp) leaves out: links on one rigid
// body, adjacent links (one movable joint apart), and the pairs the arm model declares
// allowed (arm::ArmModel::allowed_collisions).
#pragma once

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/core/types.hpp"
#include "aimpath/motion/timing.hpp"

namespace aimpath::collision {

/// What part of an operation a joint sample belongs to (the motion stage's phase, which
/// every timed and joint sample carries; motion::to_string names it).
using Phase = motion::Phase;
using motion::to_string;

/// A box in V: full side lengths, centred at X_VH's origin, sides along its axes.
struct Box {
  Vec3 size = Vec3::Zero();  // m, x y z of the box frame H
  Iso3 X_VH = Iso3::Identity();
};

/// The vehicle's hull of Table 1 as a box: L × W × H = 1.2 × 0.9 × 1.5 m (x, y, z), centred
/// on the origin of V (the centre of buoyancy). arm::default_mount() is on a bracket 0.05 m
/// below its underside (z = −0.75 m).
Box paper_hull();

/// What the arm must keep clear of, in V, and the margins: to these, and between its own links.
struct Obstacles {
  std::optional<Box> hull_box;                     // the hull as a box, or
  std::shared_ptr<const TriangleMesh> hull_mesh;   // as a mesh (takes the place of the box)
  std::shared_ptr<const TriangleMesh> surface;     // the scanned surface (p_V), or none
  double clearance = 0.02;                         // m: the smallest distance allowed, >= 0
  // m: the smallest distance between two links checked against each other, > 0 (a
  // penetration reads as 0 and must be refused). Not the scan's 2 cm: between two links of
  // one arm there is no scan noise and no drift of the vehicle, only the joints' tracking
  // error (0.3° at 0.5 m is 2.6 mm); and with it at least MotionCheckOptions::max_step (5 mm)
  // two links checked this far apart at every state cannot touch between the states.
  double self_clearance = 0.005;
};

/// The closest approach at one q: of the pairs asked for (Pairs), the one nearest its margin
/// (the smallest distance − margin; among pairs of one margin, the smallest distance).
struct Clearance {
  bool collision = false;      // some checked pair is closer than its margin
  double distance = 1e300;     // m: that pair's distance (0: touching or penetrating); 1e300
                               // when nothing is checked
  double margin = 0.0;         // m: its margin (Obstacles::clearance or ::self_clearance)
  std::string link;            // the link of that pair ("" when nothing is checked)
  std::string obstacle;        // "hull", "surface", or "self" (another link of the arm)
  std::string other_link;      // for "self": that link, the one nearer the base ("" otherwise)
};

/// Which pairs a query weighs: all, the links against the hull and the surface, or the
/// links against each other.
enum class Pairs { kAll, kObstacles, kSelf };

/// The arm at its mount and the obstacles, built once (the links' shapes as FCL objects,
/// the meshes' hierarchies); immutable after construction, so one Checker may be queried
/// from several threads at once.
class Checker {
 public:
  /// Throws InputError naming the link for a mesh shape that cannot be read (IoError when
  /// the file cannot be opened), or when clearance is negative or not finite, self_clearance
  /// not > 0 or not finite, or the hull box has a size <= 0, or a mesh has no faces.
  Checker(const arm::ArmModel& model, const Iso3& X_VB, const Obstacles& obstacles);
  ~Checker();
  Checker(Checker&&) noexcept;
  Checker& operator=(Checker&&) noexcept;

  const arm::ArmModel& model() const;
  const Iso3& X_VB() const;
  double clearance_margin() const;
  double self_clearance_margin() const;
  bool has_surface() const;
  bool has_hull() const;
  /// The pairs of link shapes checked against each other (pair_rule kChecked), as shape
  /// indices into model().collision, the one nearer the base first.
  const std::vector<std::pair<std::size_t, std::size_t>>& self_pairs() const;

  /// Every checked pair of the kinds asked for at q (dof()) in the phase's rules: (link
  /// shape, obstacle) and (link shape, link shape); the pair nearest its margin, and whether
  /// any pair is closer than its margin. Precondition: q.size() == model().dof().
  Clearance query(const Eigen::VectorXd& q, Phase phase, Pairs pairs = Pairs::kAll) const;

  /// As query(q, phase) with the vehicle moved by X_VVm (the moved vehicle frame Vm in V):
  /// the arm and the hull move with it, the surface stays where it is in V. For a hover
  /// pose's check (arm::PlaceOptions::collision_free).
  Clearance query(const Iso3& X_VVm, const Eigen::VectorXd& q, Phase phase, Pairs pairs = Pairs::kAll) const;
  /// Whether every pair the phase checks (obstacles and self) keeps its margin with the
  /// vehicle moved by X_VVm (stops at the first that does not: faster than query).
  bool clear(const Iso3& X_VVm, const Eigen::VectorXd& q, Phase phase) const;

  /// An upper bound on how far any point of any link shape moves when the joints go in a
  /// straight line from q_a to q_b: Σ_j |Δq_j| · (the farthest a shape beyond joint j
  /// reaches from it), 1 per metre for a prismatic joint. It bounds the motion of one link
  /// relative to another as well (only the joints between them count there).
  double motion_bound(const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b) const;
  /// An upper bound on how far any point of shape b moves relative to shape a (indices into
  /// model().collision; a's body nearer the base or the same) on the same straight line:
  /// the joints after a's body only, each |Δq_j| times the farthest b reaches from it. Two
  /// links' distance changes by at most this much.
  double relative_motion_bound(std::size_t a, std::size_t b, const Eigen::VectorXd& q_a,
                               const Eigen::VectorXd& q_b) const;

  struct Impl;  // the FCL objects (src/collision/checker_impl.hpp)
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace aimpath::collision
