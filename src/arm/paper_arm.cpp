// The paper's arm (Table 1), built in so the commands work without data files. Identical to
// data/arms/paper_5dof.urdf (tests/arm compares them): edit both together.
#include "aimpath/arm/arm_model.hpp"

namespace aimpath::arm {

std::string_view paper_arm_urdf() {
  static constexpr const char* kText = R"urdf(<?xml version="1.0"?>
<!-- The paper's manipulator (Table 1): PUMA-like, its first five degrees of mobility.
     waist, shoulder, elbow (position) and wrist roll, wrist pitch (orientation of the tool
     axis; roll about the tool axis is not actuated). Links 0.05, 0.5, 0.5, 0.1 m; masses
     0.4, 4, 4, 0.5 kg. Frames: base_link is the mount frame B (z along the waist axis, away
     from the vehicle); at q = 0 the arm is stretched along +x_B. tool0: z = approach a,
     x = n (Paul's n-o-a), at the tip of link 4.
     Limits, and why:
     - position: waist ±170° (cable wrap, as PUMA 560 ±160°); shoulder −150°..+30° (the arm
       hangs under the hull: from horizontal down through vertical to 60° behind it; 30° up
       lifts the elbow 0.25 m, clear of the hull ahead of the bow, where the arm works); elbow ±150° (links collide
       beyond); wrist roll ±180° (one turn, no slip ring); wrist pitch ±135° (link 4 meets
       the forearm beyond).
     - velocity: 1.0 / 0.8 / 1.0 rad/s for the big joints (electric underwater arms run at
       20–60°/s; the shoulder moves the most mass), 2.0 rad/s for the wrist.
     - effort: static load of the arm in air at full stretch, shoulder (4·0.275 + 4·0.775 +
       0.5·1.1)·9.81 ≈ 47 N·m, elbow (4·0.25 + 0.5·0.6)·9.81 ≈ 13 N·m, times ~3 for drag
       in water, acceleration and a tool payload: 150, 60 N·m; waist 100 N·m (drag), wrist 20.
     Acceleration limits are not in URDF: aimpath uses velocity / 0.5 s (full speed in half
     a second), see arm::UrdfOptions.
     Collision shapes (Table 1 gives lengths only; radii of a light underwater arm): link 1
     the waist housing, a cylinder r 0.06 m over its 0.05 m; links 2 and 3 cylinders r 0.05
     and 0.04 m over their 0.5 m with a sphere of the same radius at the joint they end in
     (elbow, wrist), so a bent joint stays covered; link 4 a cylinder r 0.03 m over its first
     0.04 m; tool0 the tool's stem and tip, a cylinder r 0.015 m over the last 0.06 m (the
     tool link's shapes alone may touch the work surface while the tool works it). -->
<robot name="paper_5dof">
  <link name="base_link"/>
  <link name="link1">
    <inertial><origin xyz="0 0 0.025"/><mass value="0.4"/>
      <inertia ixx="0.0002" iyy="0.0002" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.06" length="0.05"/></geometry></collision>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.25 0 0"/><mass value="4"/>
      <inertia ixx="0.005" iyy="0.0833" izz="0.0833" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="0.5"/></geometry></collision>
    <collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="link3">
    <inertial><origin xyz="0.25 0 0"/><mass value="4"/>
      <inertia ixx="0.005" iyy="0.0833" izz="0.0833" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.5"/></geometry></collision>
    <collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="wrist_roll_link"/>
  <link name="link4">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0002" iyy="0.0004" izz="0.0004" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.04"/></geometry></collision>
  </link>
  <link name="tool0">
    <collision><origin xyz="0 0 -0.03"/><geometry><cylinder radius="0.015" length="0.06"/></geometry></collision>
  </link>

  <joint name="waist" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" velocity="1.0" effort="100"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.618" upper="0.5236" velocity="0.8" effort="150"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.618" upper="2.618" velocity="1.0" effort="60"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="link3"/><child link="wrist_roll_link"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.1416" upper="3.1416" velocity="2.0" effort="20"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_roll_link"/><child link="link4"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.356" upper="2.356" velocity="2.0" effort="20"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link4"/><child link="tool0"/>
    <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
)urdf";
  return kText;
}

const ArmModel& paper_arm() {
  static const ArmModel model = parse_urdf(paper_arm_urdf(), "paper_5dof.urdf");
  return model;
}

}  // namespace aimpath::arm
