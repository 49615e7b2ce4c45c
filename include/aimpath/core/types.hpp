// Plain data shared by every stage: points, clouds, meshes, planes.
// Frames: everything is in the vehicle frame V (the paper's CS xyz: origin at the
// centre of buoyancy, x forward, y left, z up) unless a name says otherwise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace aimpath {

using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Iso3 = Eigen::Isometry3d;

/// A point cloud. Unorganized: height == 1 and width == points.size().
/// Organized (a range image: sonar beams × pings, an organized PCD): width × height,
/// row-major (index = row * width + col); an invalid return keeps its grid place and is
/// stored as NaN, so grid connectivity survives. Unorganized clouds hold finite points only.
struct PointCloud {
  std::vector<Vec3> points;  // p_V
  std::size_t width = 0;
  std::size_t height = 1;
  // Where the sensor that measured the points was, in V: the origin of the file's frame
  // (or a PCD's VIEWPOINT), moved by the load transform with the points. The organized
  // mesher's default sensor position.
  Vec3 sensor_V = Vec3::Zero();

  bool organized() const { return height > 1; }
  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
};

/// Indices of a triangle's three vertices, counter-clockwise seen from the sensor side.
using Face = std::array<std::uint32_t, 3>;

/// An indexed triangle mesh. vertex_normals is empty or one unit normal per vertex,
/// pointing to the outward (sensor) side.
struct TriangleMesh {
  std::vector<Vec3> vertices;  // p_V
  std::vector<Face> faces;
  std::vector<Vec3> vertex_normals;

  std::size_t num_vertices() const { return vertices.size(); }
  std::size_t num_faces() const { return faces.size(); }
};

/// A plane in the paper's normal form, Eq. (1): m·p = d with |m| = 1 and d >= 0, so m
/// points from the vehicle origin towards the plane (towards the bottom).
struct Plane {
  Vec3 m = Vec3::UnitZ() * -1.0;
  double d = 0.0;

  double signed_distance(const Vec3& p) const { return m.dot(p) - d; }
};

}  // namespace aimpath
