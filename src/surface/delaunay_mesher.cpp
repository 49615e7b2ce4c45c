#include "aimpath/surface/delaunay_mesher.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "aimpath/core/error.hpp"
#include "aimpath/surface/mesh_ops.hpp"
#include "aimpath/surface/topology.hpp"
#include "mesh_detail.hpp"

namespace aimpath::surface {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

// Per triangulation vertex: its input point, its height along the view axis (so 3D
// lengths come from the vertex itself, not from a random access into the cloud) and its
// index in the output mesh once a kept face uses it.
struct VertexInfo {
  std::uint32_t source = 0;
  std::int32_t out = -1;
  double z_P = 0.0;
};

using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, Kernel>;
using FaceBase = CGAL::Triangulation_face_base_with_info_2<std::int32_t, Kernel>;  // kept face or -1
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;

Vec3 point_P(const Delaunay::Vertex_handle& v) {
  const Kernel::Point_2& q = v->point();
  return {q.x(), q.y(), v->info().z_P};
}

void check_options(const DelaunayMeshOptions& options) {
  detail::require_positive("--max-edge", options.max_edge);
  detail::require_positive("--max-edge-factor", options.max_edge_factor);
  const double view_norm = options.view_V.norm();
  if (!(view_norm > 0.0) || !std::isfinite(view_norm)) {
    throw InputError("--view: must be a finite non-zero direction");
  }
}

}  // namespace

MeshResult mesh_delaunay(const PointCloud& cloud, const DelaunayMeshOptions& options) {
  check_options(options);
  if (cloud.size() >= UINT32_MAX) throw InputError("delaunay meshing: more than 2^32 points");

  MeshResult result;
  MeshStats& stats = result.stats;
  stats.method = MeshMethod::kDelaunay;
  stats.points_in = cloud.size();

  // Frame P whose z axis points to the sensor (−view): CCW in P's xy plane is then CCW
  // seen from the sensor. For the default view P is V itself.
  const Vec3 up_V = -options.view_V.normalized();
  const Mat3 R_PV = Eigen::Quaterniond::FromTwoVectors(up_V, Vec3::UnitZ()).toRotationMatrix();
  const bool identity = up_V == Vec3::UnitZ();

  std::vector<std::pair<Kernel::Point_2, VertexInfo>> projected;
  projected.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3& p_V = cloud.points[i];
    if (!p_V.allFinite()) continue;
    const Vec3 p_P = identity ? p_V : Vec3(R_PV * p_V);
    projected.emplace_back(Kernel::Point_2(p_P.x(), p_P.y()), VertexInfo{static_cast<std::uint32_t>(i), -1, p_P.z()});
  }
  stats.points_invalid = cloud.size() - projected.size();
  if (projected.size() < 3) {
    throw ProcessingError("delaunay meshing: " + std::to_string(projected.size()) + " finite points of " +
                          std::to_string(cloud.size()) + ", need at least 3");
  }

  // Range insertion: CGAL sorts the points along a Hilbert curve first.
  Delaunay dt(projected.begin(), projected.end());
  projected.clear();
  projected.shrink_to_fit();
  if (dt.dimension() < 2) {
    throw ProcessingError("delaunay meshing: all " + std::to_string(stats.points_in - stats.points_invalid) +
                          " points are collinear seen along the view direction");
  }

  double max_edge = 0.0;
  if (options.max_edge) {
    max_edge = *options.max_edge;
  } else {
    // Median over the edges of an evenly spread sample of faces: within a fraction of a
    // percent of the full median, at a fraction of its cost.
    constexpr std::size_t kMaxSamples = 200000;
    const std::size_t stride = std::max<std::size_t>(1, dt.number_of_faces() / kMaxSamples);
    std::vector<double> length2;
    length2.reserve(3 * (dt.number_of_faces() / stride + 1));
    std::size_t i = 0;
    for (auto fh = dt.finite_faces_begin(); fh != dt.finite_faces_end(); ++fh, ++i) {
      if (i % stride) continue;
      const Vec3 a = point_P(fh->vertex(0)), b = point_P(fh->vertex(1)), c = point_P(fh->vertex(2));
      length2.push_back((b - a).squaredNorm());
      length2.push_back((c - b).squaredNorm());
      length2.push_back((a - c).squaredNorm());
    }
    auto mid = length2.begin() + static_cast<std::ptrdiff_t>(length2.size() / 2);
    std::nth_element(length2.begin(), mid, length2.end());
    max_edge = options.max_edge_factor * std::sqrt(*mid);
  }
  stats.max_edge = max_edge;

  // Keep a face unless an edge is too long or it is degenerate in 3D. Output vertices are
  // numbered as kept faces first use them: the triangulation's spatial order, so the
  // mesh is memory-coherent whatever the input order.
  const double max2 = max_edge * max_edge;
  TriangleMesh& mesh = result.mesh;
  mesh.faces.reserve(dt.number_of_faces());
  result.source_index.reserve(dt.number_of_vertices());
  std::vector<Vec3> normals_P;
  normals_P.reserve(dt.number_of_vertices());
  for (auto fh = dt.finite_faces_begin(); fh != dt.finite_faces_end(); ++fh) {
    fh->info() = -1;
    const Vec3 a = point_P(fh->vertex(0)), b = point_P(fh->vertex(1)), c = point_P(fh->vertex(2));
    if ((b - a).squaredNorm() > max2 || (c - b).squaredNorm() > max2 || (a - c).squaredNorm() > max2) {
      ++stats.dropped_long_edges;
      continue;
    }
    const Vec3 normal_P = (b - a).cross(c - a);
    // A face whose normal is not towards the sensor in floating point is seen edge-on
    // (exactly CCW in projection, but a vertical sliver): as degenerate for a tool axis.
    if (!(normal_P.z() > 0.0) || detail::degenerate_by_edges(b - a, c - a, c - b, normal_P)) {
      ++stats.dropped_degenerate;
      continue;
    }
    fh->info() = static_cast<std::int32_t>(mesh.faces.size());
    Face face;
    for (int k = 0; k < 3; ++k) {
      VertexInfo& info = fh->vertex(k)->info();
      if (info.out < 0) {
        info.out = static_cast<std::int32_t>(result.source_index.size());
        result.source_index.push_back(info.source);
        normals_P.push_back(Vec3::Zero());
      }
      face[k] = static_cast<std::uint32_t>(info.out);
      // Area-weighted vertex normals, summed in P (a rotation commutes with the sum).
      normals_P[face[k]] += normal_P;
    }
    mesh.faces.push_back(face);
  }
  if (mesh.faces.empty()) {
    throw ProcessingError("delaunay meshing: no triangle has all edges within max edge " + detail::format_number(max_edge) + " m");
  }

  if (options.compute_boundary_loops) {
    // A border edge lies between a kept face and a dropped or infinite one; CGAL's
    // neighbor(k) is across the edge opposite vertex k.
    std::vector<std::array<std::uint32_t, 2>> border;
    for (auto fh = dt.finite_faces_begin(); fh != dt.finite_faces_end(); ++fh) {
      if (fh->info() < 0) continue;
      for (int k = 0; k < 3; ++k) {
        const auto nb = fh->neighbor(k);
        if (!dt.is_infinite(nb) && nb->info() >= 0) continue;
        border.push_back({static_cast<std::uint32_t>(fh->vertex(Delaunay::ccw(k))->info().out),
                          static_cast<std::uint32_t>(fh->vertex(Delaunay::cw(k))->info().out)});
      }
    }
    stats.boundary_loops = count_edge_loops(border);
  }
  dt.clear();

  mesh.vertices.resize(result.source_index.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) mesh.vertices[v] = cloud.points[result.source_index[v]];
  mesh.vertex_normals.resize(normals_P.size());
  const Mat3 R_VP = R_PV.transpose();
  for (std::size_t v = 0; v < normals_P.size(); ++v) {
    mesh.vertex_normals[v] = identity ? normals_P[v].normalized() : Vec3(R_VP * normals_P[v].normalized());
  }

  stats.triangles = mesh.faces.size();
  stats.points_used = mesh.vertices.size();
  stats.points_dropped = stats.points_in - stats.points_used;
  return result;
}

}  // namespace aimpath::surface
