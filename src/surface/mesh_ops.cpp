#include "aimpath/surface/mesh_ops.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "aimpath/core/error.hpp"
#include "mesh_detail.hpp"

namespace aimpath::surface {

bool is_degenerate_triangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  if (!a.allFinite() || !b.allFinite() || !c.allFinite()) return true;
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;
  const Vec3 bc = c - b;
  const double longest2 = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  const double twice_area = ab.cross(ac).norm();
  return !(twice_area > kDegenerateRelativeArea * longest2);
}

std::size_t remove_degenerate_faces(TriangleMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  const std::size_t before = mesh.faces.size();
  std::size_t kept = 0;
  for (const Face& f : mesh.faces) {
    if (f[0] >= n || f[1] >= n || f[2] >= n) continue;
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    if (is_degenerate_triangle(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]])) continue;
    mesh.faces[kept++] = f;
  }
  mesh.faces.resize(kept);
  return before - kept;
}

std::size_t remove_long_edge_faces(TriangleMesh& mesh, double max_edge) {
  detail::require_positive("remove_long_edge_faces: max_edge", max_edge);
  const double max2 = max_edge * max_edge;
  const std::size_t before = mesh.faces.size();
  std::size_t kept = 0;
  for (const Face& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    if ((b - a).squaredNorm() > max2 || (c - b).squaredNorm() > max2 || (a - c).squaredNorm() > max2) continue;
    mesh.faces[kept++] = f;
  }
  mesh.faces.resize(kept);
  return before - kept;
}

std::vector<std::uint32_t> remove_unused_vertices(TriangleMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  std::vector<std::uint32_t> new_index(n, UINT32_MAX);
  for (const Face& f : mesh.faces) {
    for (std::uint32_t v : f) new_index[v] = 0;
  }
  std::vector<std::uint32_t> old_index;
  old_index.reserve(n);
  for (std::uint32_t v = 0; v < n; ++v) {
    if (new_index[v] == UINT32_MAX) continue;
    new_index[v] = static_cast<std::uint32_t>(old_index.size());
    old_index.push_back(v);
  }
  for (Face& f : mesh.faces) {
    for (std::uint32_t& v : f) v = new_index[v];
  }
  std::vector<Vec3> vertices(old_index.size());
  for (std::size_t i = 0; i < old_index.size(); ++i) vertices[i] = mesh.vertices[old_index[i]];
  mesh.vertices = std::move(vertices);
  if (mesh.vertex_normals.size() == n) {
    std::vector<Vec3> normals(old_index.size());
    for (std::size_t i = 0; i < old_index.size(); ++i) normals[i] = mesh.vertex_normals[old_index[i]];
    mesh.vertex_normals = std::move(normals);
  }
  return old_index;
}

std::vector<Vec3> face_normals(const TriangleMesh& mesh) {
  std::vector<Vec3> normals(mesh.faces.size());
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    const Face& f = mesh.faces[i];
    const Vec3 n = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    const double len = n.norm();
    normals[i] = len > 0.0 && std::isfinite(len) ? Vec3(n / len) : Vec3::Zero();
  }
  return normals;
}

std::size_t orient_faces_to_view(TriangleMesh& mesh, const Vec3& view_V) {
  std::size_t flipped = 0;
  for (Face& f : mesh.faces) {
    const Vec3 n = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    if (n.dot(view_V) > 0.0) {
      std::swap(f[1], f[2]);
      ++flipped;
    }
  }
  return flipped;
}

std::size_t orient_faces_to_point(TriangleMesh& mesh, const Vec3& p_VS) {
  std::size_t flipped = 0;
  for (Face& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    const Vec3 n = (b - a).cross(c - a);
    const Vec3 to_sensor = p_VS - (a + b + c) / 3.0;
    if (n.dot(to_sensor) < 0.0) {
      std::swap(f[1], f[2]);
      ++flipped;
    }
  }
  return flipped;
}

void compute_vertex_normals(TriangleMesh& mesh) {
  mesh.vertex_normals.assign(mesh.vertices.size(), Vec3::Zero());
  for (const Face& f : mesh.faces) {
    // The unnormalized cross product is twice the area times the unit normal: summing it
    // weights each face by its area.
    const Vec3 n = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    if (!n.allFinite()) continue;
    for (std::uint32_t v : f) mesh.vertex_normals[v] += n;
  }
  for (Vec3& n : mesh.vertex_normals) {
    const double len = n.norm();
    n = len > 0.0 ? Vec3(n / len) : Vec3::Zero();
  }
}

double median_edge_length(const TriangleMesh& mesh, std::size_t max_samples) {
  const std::size_t n_faces = mesh.faces.size();
  if (n_faces == 0) return 0.0;
  const std::size_t stride = std::max<std::size_t>(1, n_faces / std::max<std::size_t>(1, max_samples));
  std::vector<double> length2;
  length2.reserve(3 * (n_faces / stride + 1));
  for (std::size_t i = 0; i < n_faces; i += stride) {
    const Face& f = mesh.faces[i];
    for (int e = 0; e < 3; ++e) {
      length2.push_back((mesh.vertices[f[(e + 1) % 3]] - mesh.vertices[f[e]]).squaredNorm());
    }
  }
  auto mid = length2.begin() + static_cast<std::ptrdiff_t>(length2.size() / 2);
  std::nth_element(length2.begin(), mid, length2.end());
  return std::sqrt(*mid);
}

}  // namespace aimpath::surface
