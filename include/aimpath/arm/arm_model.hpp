// A serial arm as the kinematics needs it (the fixed model, as MuJoCo's mjModel): its
// joints in chain order with origins, axes and limits, loaded from URDF; and its mount
// pose on the vehicle X_VB. The paper's 5-DOF PUMA-like arm (Table 1) is built in and in
// data/arms/paper_5dof.urdf.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::arm {

struct ArmJoint {
  enum class Type { kRevolute, kPrismatic };
  std::string name;
  Type type = Type::kRevolute;
  Iso3 X_PJ = Iso3::Identity();  // joint frame in the previous joint's frame (fixed joints folded in)
  Vec3 axis_J = Vec3::UnitZ();   // unit axis in the joint frame
  double lower = -1e9, upper = 1e9;  // rad or m (continuous joints: ±1e9)
  double velocity = 0.0;             // rad/s or m/s, > 0
  double acceleration = 0.0;         // rad/s² or m/s², > 0
  double effort = 0.0;               // N·m or N (as given; 0 when not given)
};

/// One <collision> shape of a link on the chain, as URDF gives it (box, cylinder, sphere,
/// mesh). It moves with `body`: -1 = the base frame B, i = the frame after joint i's motion
/// (fixed joints folded in, as for ArmJoint::X_PJ). Checked by the collision stage.
struct CollisionShape {
  enum class Type { kBox, kCylinder, kSphere, kMesh };
  std::string link;     // the URDF link it belongs to
  int body = -1;        // -1: B; i: after joint i
  Iso3 X_FS = Iso3::Identity();  // shape frame S in the body frame F
  Type type = Type::kSphere;
  Vec3 size = Vec3::Zero();  // box: full side lengths; cylinder: (radius, length along z_S, 0);
                             // sphere: (radius, 0, 0); mesh: the scale per axis
  std::string mesh_file;     // mesh only: the file (relative names resolved against the URDF's folder)
  bool tool = false;         // on the tool link: the tool tip, which may touch the work surface
};

/// A pair of links the collision stage does not check against each other, as MoveIt's SRDF
/// declares it (`<disable_collisions link1="link3" link2="tool0" reason="Adjacent"/>`): a
/// contact the shapes make by construction, or one the arm's design rules out. The order
/// of the two names carries no meaning.
struct AllowedCollision {
  std::string link1, link2;
  std::string reason;  // as given ("" when not given)
};

struct ArmModel {
  std::string name;
  std::string base_link;
  std::string tool_link;
  std::vector<ArmJoint> joints;   // base to tool
  Iso3 X_LT = Iso3::Identity();   // tool frame in the last joint's frame; tool z = approach a
  std::vector<CollisionShape> collision;  // the chain's links' <collision> shapes, base to tool
  std::vector<AllowedCollision> allowed_collisions;  // link pairs not checked against each other

  /// Whether links a and b (either order) are declared an allowed collision.
  bool collision_allowed(std::string_view a, std::string_view b) const;

  std::size_t dof() const { return joints.size(); }
  std::vector<std::string> joint_names() const;
  /// Clamps q into the position limits.
  Eigen::VectorXd clamp(const Eigen::VectorXd& q) const;
};

struct UrdfOptions {
  std::string tool_link;       // the chain's tip; "" = the only leaf link of the tree
  double accel_time = 0.5;     // s: acceleration limit = velocity limit / accel_time (URDF has none)
};

/// Parses URDF text (name stands for the file in messages). The chain runs from the root
/// link to the tool link; fixed joints are folded into the next origin; revolute,
/// continuous and prismatic joints become ArmJoints. Throws InputError naming the file
/// and the element: not URDF/XML (the parser's message), no movable joint, a branching
/// tree without options.tool_link, an unknown tool link, more than 16 movable joints, a
/// floating or planar joint in the chain, a zero axis, a movable joint without
/// <limit velocity> > 0, lower > upper; elements nested more than 100 deep ("arm.urdf: line
/// 7: elements nested deeper than 100 levels", found by a scan before parsing: the XML
/// parser recurses per element).
/// The <collision> shapes of the links on the chain (root to tool link) fill
/// ArmModel::collision; a non-positive or non-finite size is an InputError naming the link.
/// `<disable_collisions link1= link2= reason=>` elements directly under <robot> (the SRDF's
/// element, carried in the URDF: urdfdom and MuJoCo ignore it) fill
/// ArmModel::allowed_collisions; one without link1 or link2, naming a link the URDF does
/// not have, or a link with itself is an InputError naming the line ("arm.urdf: line 40:
/// <disable_collisions>: link2 'lnk4' is not a link of the robot").
ArmModel parse_urdf(std::string_view xml, std::string_view name, const UrdfOptions& options = {});

/// Reads and parses a URDF file. Throws IoError when it cannot be read, else as parse_urdf.
ArmModel load_urdf(const std::filesystem::path& path, const UrdfOptions& options = {});

/// The URDF text of the paper's arm (identical to data/arms/paper_5dof.urdf).
std::string_view paper_arm_urdf();

/// The paper's arm, parsed from paper_arm_urdf().
const ArmModel& paper_arm();

/// X_VB from "x y z roll pitch yaw" (metres, degrees; R = Rz(yaw)·Ry(pitch)·Rx(roll), as URDF).
Iso3 mount_pose(double x, double y, double z, double roll_deg, double pitch_deg, double yaw_deg);

/// The default mount of the arm on the vehicle: under its front, beside the camera, on a
/// bracket 0.05 m below the underside of the 1.5 m tall vehicle (Table 1), waist axis
/// pointing down (roll 180°): x = 0.3 m, y = 0, z = −0.8 m. The shoulder is then 0.65 m
/// above a bottom at z = −1.5 m; with the tool pointing down the arm reaches the bottom out
/// to ≈ 0.84 m from the waist axis (x ≈ 0.3..1.1 m ahead) and the top of the demo's pipe
/// (x = 1 m) easily. All demo work lies ahead of the waist axis, so the waist never needs
/// to turn through its ±170° limit behind the mount, and no demo path passes right under
/// the waist axis (where the waist would have to spin).
Iso3 default_mount();
inline constexpr const char* kDefaultMountText = "0.3 0 -0.8 180 0 0";

}  // namespace aimpath::arm
