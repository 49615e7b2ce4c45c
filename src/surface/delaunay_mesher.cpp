#include "aimpath/surface/delaunay_mesher.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "aimpath/core/error.hpp"
#include "aimpath/core/huge_pages.hpp"
#include "aimpath/surface/mesh_ops.hpp"
#include "aimpath/surface/topology.hpp"
#include "delaunay2d.hpp"
#include "hilbert_order.hpp"
#include "local_spacing.hpp"
#include "mesh_detail.hpp"

namespace aimpath::surface {
namespace {

void check_options(const DelaunayMeshOptions& options) {
  detail::require_positive("--max-edge", options.max_edge);
  detail::require_positive("spacing_factor", options.spacing_factor);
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

  // The finite points, inserted in BRIO order (hilbert_order.hpp: rounds of a sample
  // by a hash of the coordinates, each in Hilbert order; as CGAL's spatial sort, whose
  // sparse first rounds save the flips a plain Hilbert order's frontier costs). CGAL's
  // range insertion sorts too, but through an index array into the points (a cache miss
  // per comparison); a radix sort on the curve index avoids that.
  // The big arrays get transparent huge pages (core/huge_pages.hpp): first touching 4 KiB
  // pages is dear on a VM. Figures for both: docs/performance.md, Meshing.
  std::vector<std::uint32_t> finite;
  reserve_huge(finite, cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.points[i].allFinite()) finite.push_back(static_cast<std::uint32_t>(i));
  }
  const std::size_t n_finite = finite.size();
  stats.points_invalid = cloud.size() - n_finite;
  if (n_finite < 3) {
    throw ProcessingError("delaunay meshing: " + std::to_string(n_finite) + " finite points of " +
                          std::to_string(cloud.size()) + ", need at least 3");
  }
  if (n_finite > detail::kMaxTriangulationPoints) {
    throw InputError("delaunay meshing: more than " + std::to_string(detail::kMaxTriangulationPoints) + " finite points");
  }
  auto to_P = [&](std::uint32_t i) -> Vec3 { return identity ? cloud.points[i] : Vec3(R_PV * cloud.points[i]); };
  std::vector<std::uint32_t> order = detail::brio_order(n_finite, [&](std::size_t k) {
    const Vec3 p_P = to_P(finite[k]);
    return std::pair(p_P.x(), p_P.y());
  });
  for (std::uint32_t& i : order) i = finite[i];  // place -> source point
  finite = {};

  // By place k in that order: the point's plane coordinates (the triangulation's input),
  // its height and its source index, read once in that order (the triangulation and the
  // face pass then read memory that follows the plane). A vertex is named by its place.
  std::vector<detail::Point2> xy;
  std::vector<double> sorted_z;
  std::vector<std::uint32_t> sorted_source;
  reserve_huge(xy, n_finite);
  reserve_huge(sorted_z, n_finite);
  reserve_huge(sorted_source, n_finite);
  constexpr std::size_t kPrefetch = 16;  // the source points are read in random order
  for (std::size_t k = 0; k < n_finite; ++k) {
    if (k + kPrefetch < n_finite) __builtin_prefetch(&cloud.points[order[k + kPrefetch]]);
    const std::uint32_t source = order[k];
    const Vec3 p_P = to_P(source);
    xy.push_back({p_P.x(), p_P.y()});
    sorted_z.push_back(p_P.z());
    sorted_source.push_back(source);
  }
  order = {};

  // Each point is located from the triangle of the one inserted before (delaunay2d.hpp:
  // exact predicates, flat arrays). Of points with the same projection the last one
  // inserted is kept: such points share a round and a key and the sort is stable, so
  // that is the last in the cloud.
  const detail::Triangulation2 dt = detail::triangulate(xy.data(), n_finite);
  if (dt.empty()) {
    throw ProcessingError("delaunay meshing: all " + std::to_string(n_finite) +
                          " points are collinear seen along the view direction");
  }
  const std::vector<detail::Triangle2>& triangles = dt.triangles;
  auto point_P = [&](std::uint32_t v) { return Vec3(xy[v].x, xy[v].y, sorted_z[v]); };

  // The edge limit: a length in 3D given by the caller, or by default the local rule, in
  // P: an edge is kept when its projection on P's plane is at most spacing_factor × the
  // larger local spacing of its two ends (local_spacing.hpp; reach2 holds that limit,
  // squared, by place), and its rise along P's z at most that or, if more, the noise
  // floor: kRiseOverMedian × the median rise of the edges.
  const bool global_limit = options.max_edge.has_value();
  const double max_edge = options.max_edge.value_or(0.0);
  stats.max_edge = max_edge;
  std::vector<double> reach2;
  double rise_floor2 = 0.0;
  if (!global_limit) {
    reach2 = detail::grid_spacing(xy.data(), n_finite);
    const double factor2 = options.spacing_factor * options.spacing_factor;
    for (double& s : reach2) s = factor2 * s * s;
    stats.spacing_factor = options.spacing_factor;
    // The median rise over the edges at the vertices of every stride-th place (each edge
    // met from either end): within a fraction of a percent of the full median.
    constexpr std::size_t kMaxSampleVertices = 10000;
    const std::size_t sample_stride = std::max<std::size_t>(1, n_finite / kMaxSampleVertices);
    std::vector<double> rise2;
    rise2.reserve(8 * (n_finite / sample_stride + 1));
    for (std::size_t k = 0; k < n_finite; k += sample_stride) {
      const std::uint32_t v = dt.vertex_of[k];
      detail::for_each_incident(dt, v, [&](std::uint32_t t, int i) {
        const std::uint32_t neighbour = triangles[t].v[static_cast<std::size_t>((i + 1) % 3)];
        if (neighbour != detail::kInfiniteVertex) rise2.push_back(std::pow(sorted_z[neighbour] - sorted_z[v], 2));
      });
    }
    if (!rise2.empty()) {
      auto mid = rise2.begin() + static_cast<std::ptrdiff_t>(rise2.size() / 2);
      std::nth_element(rise2.begin(), mid, rise2.end());
      rise_floor2 = detail::kRiseOverMedian * detail::kRiseOverMedian * *mid;
    }
  }
  auto too_long = [&](std::uint32_t u, std::uint32_t v, const Vec3& d_P) {
    if (global_limit) return d_P.squaredNorm() > max_edge * max_edge;
    const double limit2 = std::max(reach2[u], reach2[v]);
    return d_P.head<2>().squaredNorm() > limit2 || d_P.z() * d_P.z() > std::max(limit2, rise_floor2);
  };

  // Keep a face unless an edge is too long or it is degenerate in 3D. Output vertices are
  // numbered as kept faces first use them: the triangulation's creation order, which
  // follows the Hilbert order, so the mesh is memory-coherent whatever the input order.
  TriangleMesh& mesh = result.mesh;
  reserve_huge(mesh.faces, triangles.size());
  reserve_huge(result.source_index, dt.vertices);
  reserve_huge(mesh.vertices, dt.vertices);
  // Area-weighted vertex normals, summed in P (a rotation commutes with the sum), then
  // normalized and turned to V in place.
  std::vector<Vec3>& normals_P = mesh.vertex_normals;
  const bool normals = options.compute_vertex_normals;
  if (normals) reserve_huge(normals_P, dt.vertices);
  std::vector<std::int32_t> out_index;  // output vertex by place
  reserve_huge(out_index, n_finite);
  out_index.assign(n_finite, -1);
  std::vector<std::uint8_t> kept;  // by triangle: 1 where it is an output face (0 for ghosts)
  reserve_huge(kept, triangles.size());
  std::vector<std::int32_t> face_of;  // by triangle: its output face, or kNoFace (topology only)
  if (options.compute_topology) reserve_huge(face_of, triangles.size());
  // The shortest projected edge, squared (min_separation; the default view only, where the
  // vertices are the projected points themselves).
  double min_edge2 = std::numeric_limits<double>::infinity();
  // The triangles' vertices are read in triangle order, which jumps where a triangle was
  // created by an early (sparse) round of the insertion order: their points are
  // prefetched kFacePrefetch triangles ahead (a hint only; ghosts' infinite vertex skipped).
  constexpr std::size_t kFacePrefetch = 32;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    if (t + kFacePrefetch < triangles.size()) {
      for (const std::uint32_t v : triangles[t + kFacePrefetch].v) {
        if (v == detail::kInfiniteVertex) continue;
        __builtin_prefetch(&xy[v]);
        __builtin_prefetch(&sorted_z[v]);
        __builtin_prefetch(&out_index[v]);
        if (!global_limit) __builtin_prefetch(&reach2[v]);
      }
    }
    const detail::Triangle2& tri = triangles[t];
    kept.push_back(0);
    if (options.compute_topology) face_of.push_back(kNoFace);
    if (detail::Triangulation2::is_ghost(tri)) continue;
    const Vec3 a = point_P(tri.v[0]), b = point_P(tri.v[1]), c = point_P(tri.v[2]);
    // every edge of the triangulation is an edge of a finite triangle (a hull edge too)
    min_edge2 = std::min({min_edge2, (b - a).head<2>().squaredNorm(), (c - b).head<2>().squaredNorm(),
                          (a - c).head<2>().squaredNorm()});
    if (too_long(tri.v[0], tri.v[1], b - a) || too_long(tri.v[1], tri.v[2], c - b) || too_long(tri.v[2], tri.v[0], a - c)) {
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
    kept.back() = 1;
    if (options.compute_topology) face_of.back() = static_cast<std::int32_t>(mesh.faces.size());
    const Vec3* corner_P[3] = {&a, &b, &c};
    Face face;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t place = tri.v[static_cast<std::size_t>(k)];
      if (out_index[place] < 0) {
        out_index[place] = static_cast<std::int32_t>(result.source_index.size());
        const std::uint32_t source = sorted_source[place];
        result.source_index.push_back(source);
        // For the default view the point in P is the cloud's point itself, bit for bit,
        // and at hand (the cloud would be read in random order).
        mesh.vertices.push_back(identity ? *corner_P[k] : cloud.points[source]);
        if (normals) normals_P.push_back(Vec3::Zero());
      }
      face[k] = static_cast<std::uint32_t>(out_index[place]);
      if (normals) normals_P[face[k]] += normal_P;
    }
    mesh.faces.push_back(face);
  }
  if (mesh.faces.empty()) {
    throw ProcessingError(global_limit ? "delaunay meshing: no triangle has all edges within max edge " + detail::format_number(max_edge) + " m"
                                       : "delaunay meshing: no triangle has all edges within " + detail::format_number(options.spacing_factor) + " local spacings");
  }

  if (options.compute_boundary_loops) {
    // A border edge lies between a kept face and a dropped or ghost one; adjacent[k] is
    // across the edge opposite vertex k.
    std::vector<std::array<std::uint32_t, 2>> border;
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      if (!kept[t]) continue;
      const detail::Triangle2& tri = triangles[t];
      for (std::size_t k = 0; k < 3; ++k) {
        if (kept[tri.adjacent[k] / 3]) continue;
        border.push_back({static_cast<std::uint32_t>(out_index[tri.v[(k + 1) % 3]]),
                          static_cast<std::uint32_t>(out_index[tri.v[(k + 2) % 3]])});
      }
    }
    stats.boundary_loops = count_edge_loops(border);
  }

  if (options.compute_topology) {
    // Edge e of a face runs from its vertex e to e + 1: across it lies the triangle
    // opposite its vertex e + 2. A planar triangulation has at most two triangles on an
    // edge, so this is build_topology's answer for the kept faces.
    if (mesh.faces.size() >= static_cast<std::size_t>(INT32_MAX))
      throw InputError("delaunay meshing: " + std::to_string(mesh.faces.size()) + " faces, at most 2^31 - 1 supported");
    MeshTopology& topology = result.topology.emplace();
    reserve_huge(topology.neighbour, mesh.faces.size());
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      if (face_of[t] == kNoFace) continue;
      const detail::Triangle2& tri = triangles[t];
      topology.neighbour.push_back({face_of[tri.adjacent[2] / 3], face_of[tri.adjacent[0] / 3],
                                    face_of[tri.adjacent[1] / 3]});
    }
  }
  // Two vertices closer than the shortest edge would be a shorter edge (the nearest
  // neighbour graph is part of the Delaunay triangulation); the margin covers rounding.
  if (identity && std::isfinite(min_edge2)) result.min_separation = std::sqrt(min_edge2) * (1.0 - 1e-9);

  const Mat3 R_VP = R_PV.transpose();
  for (Vec3& normal : mesh.vertex_normals) normal = identity ? normal.normalized() : Vec3(R_VP * normal.normalized());

  stats.triangles = mesh.faces.size();
  stats.points_used = mesh.vertices.size();
  stats.points_dropped = stats.points_in - stats.points_used;
  return result;
}

}  // namespace aimpath::surface
