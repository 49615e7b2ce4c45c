// Small arms and obstacles with known geometry for the collision tests.
#pragma once

#include <cmath>
#include <string>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/core/types.hpp"

namespace aimpath::collision::test {

/// One revolute joint about `axis` at the base, a link along +x whose collision shape is
/// `shape_xml` (a <collision> element or several), tool at x = tool_x.
inline arm::ArmModel one_joint_arm(const std::string& shape_xml, const std::string& axis = "0 1 0",
                                   double tool_x = 0.5, const std::string& tip_xml = "") {
  const std::string xml = R"(<robot name="one"><link name="base"/><link name="arm">)" + shape_xml +
                          R"(</link><link name="tip">)" + tip_xml + R"(</link>
    <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz=")" + axis +
                          R"("/><limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
    <joint name="t" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz=")" +
                          std::to_string(tool_x) + R"( 0 0"/></joint></robot>)";
  return arm::parse_urdf(xml, "one.urdf");
}

/// A planar 2-joint arm about z: links of 0.5 m along x, each a cylinder of radius r.
inline arm::ArmModel planar_arm(double r = 0.03) {
  const std::string cyl = R"(<collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius=")" +
                          std::to_string(r) + R"(" length="0.5"/></geometry></collision>)";
  const std::string xml = R"(<robot name="planar"><link name="base"/><link name="l1">)" + cyl +
                          R"(</link><link name="l2">)" + cyl + R"(</link><link name="tip"/>
    <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
      <limit lower="-3.1" upper="3.1" velocity="1" effort="1"/></joint>
    <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
      <limit lower="-3.1" upper="3.1" velocity="1" effort="1"/></joint>
    <joint name="t" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.5 0 0"/></joint></robot>)";
  return arm::parse_urdf(xml, "planar.urdf");
}

/// A square of side 2·half in the plane z = z0 (two triangles, normal +z).
inline TriangleMesh plane_mesh(double z0, double half = 5.0) {
  TriangleMesh m;
  m.vertices = {Vec3(-half, -half, z0), Vec3(half, -half, z0), Vec3(half, half, z0), Vec3(-half, half, z0)};
  m.faces = {Face{0, 1, 2}, Face{0, 2, 3}};
  return m;
}

}  // namespace aimpath::collision::test
