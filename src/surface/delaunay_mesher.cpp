#include "aimpath/surface/delaunay_mesher.hpp"

// The triangulation's vertex and face blocks come from a HugeArena while the mesher runs
// (see huge_arena.hpp). CGAL takes its containers' allocator from this macro; it must be
// set before the first CGAL header. The triangulation's types hold a type of this file's
// anonymous namespace (FaceSlot), so their instantiations with this allocator are this
// file's own and meet no other translation unit's.
#include "huge_arena.hpp"
#define CGAL_ALLOCATOR(T) aimpath::surface::detail::ArenaAllocator<T>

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
#include "aimpath/core/huge_pages.hpp"
#include "aimpath/surface/mesh_ops.hpp"
#include "aimpath/surface/topology.hpp"
#include "hilbert_order.hpp"
#include "mesh_detail.hpp"

namespace aimpath::surface {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

// A triangulation vertex's info is its place in the Hilbert order: the index of its
// height and source point in the sorted arrays (4 bytes per vertex, and lookups that
// follow the triangulation's own memory order).
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
// A face's info: its index in the output mesh, or -1 where it is not kept.
struct FaceSlot {
  std::int32_t index = -1;
};
using FaceBase = CGAL::Triangulation_face_base_with_info_2<FaceSlot, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;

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

  // The finite points, inserted in Hilbert order. CGAL's range insertion sorts too, but
  // through an index array into the points (a cache miss per comparison); a radix sort on
  // the curve index is several times faster. Nothing but indices is copied: on a machine
  // where first touching memory is slow, every megabyte not allocated counts.
  // The big arrays get transparent huge pages (core/huge_pages.hpp): on a VM a first
  // touched 4 KiB page costs ~10 µs, which would be a third of the time at 10^6 points.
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
  auto to_P = [&](std::uint32_t i) -> Vec3 { return identity ? cloud.points[i] : Vec3(R_PV * cloud.points[i]); };
  std::vector<std::uint32_t> order = detail::hilbert_order(n_finite, [&](std::size_t k) {
    const Vec3 p_P = to_P(finite[k]);
    return std::pair(p_P.x(), p_P.y());
  });
  for (std::uint32_t& i : order) i = finite[i];  // place -> source point
  finite = {};

  // Each point is located from the face of the one inserted before. Of points with the
  // same projection the last one inserted is kept. A vertex's info is its place k in
  // this order, which indexes its height and its source point. Every stride-th vertex is
  // kept as a sample for the default max edge (insertion never removes a vertex, so the
  // handles stay valid).
  constexpr std::size_t kMaxSampleVertices = 10000;
  const std::size_t sample_stride = std::max<std::size_t>(1, n_finite / kMaxSampleVertices);
  std::vector<Delaunay::Vertex_handle> samples;
  samples.reserve(n_finite / sample_stride + 1);
  std::vector<double> sorted_z;
  std::vector<std::uint32_t> sorted_source;
  reserve_huge(sorted_z, n_finite);
  reserve_huge(sorted_source, n_finite);
  sorted_z.resize(n_finite);
  sorted_source.resize(n_finite);
  const detail::HugeArena arena;  // outlives dt, which frees its blocks into it
  Delaunay dt;
  Delaunay::Face_handle hint;
  constexpr std::size_t kPrefetch = 8;  // the source points are read in random order
  for (std::uint32_t k = 0; k < n_finite; ++k) {
    if (k + kPrefetch < n_finite) __builtin_prefetch(&cloud.points[order[k + kPrefetch]]);
    const std::uint32_t source = order[k];
    const Vec3 p_P = to_P(source);
    sorted_z[k] = p_P.z();
    sorted_source[k] = source;
    const Delaunay::Vertex_handle v = dt.insert(Kernel::Point_2(p_P.x(), p_P.y()), hint);
    v->info() = k;
    hint = v->face();
    if (k % sample_stride == 0) samples.push_back(v);
  }
  order = {};
  if (dt.dimension() < 2) {
    throw ProcessingError("delaunay meshing: all " + std::to_string(n_finite) +
                          " points are collinear seen along the view direction");
  }
  auto point_P = [&](const Delaunay::Vertex_handle& v) {
    const Kernel::Point_2& q = v->point();
    return Vec3(q.x(), q.y(), sorted_z[v->info()]);
  };

  double max_edge = 0.0;
  if (options.max_edge) {
    max_edge = *options.max_edge;
  } else {
    // Median over the edges at an evenly spread sample of vertices (each edge is met from
    // either end, as it is from either face): within a fraction of a percent of the full
    // median, without a pass over every face.
    std::vector<double> length2;
    length2.reserve(8 * samples.size());
    for (const Delaunay::Vertex_handle& v : samples) {
      const Vec3 p = point_P(v);
      Delaunay::Vertex_circulator neighbour = dt.incident_vertices(v), done = neighbour;
      if (neighbour == nullptr) continue;
      do {
        if (!dt.is_infinite(neighbour)) length2.push_back((point_P(neighbour) - p).squaredNorm());
      } while (++neighbour != done);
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
  reserve_huge(mesh.faces, dt.number_of_faces());
  reserve_huge(result.source_index, dt.number_of_vertices());
  // Area-weighted vertex normals, summed in P (a rotation commutes with the sum), then
  // normalized and turned to V in place.
  std::vector<Vec3>& normals_P = mesh.vertex_normals;
  reserve_huge(normals_P, dt.number_of_vertices());
  std::vector<std::int32_t> out_index;  // output vertex by sorted place
  reserve_huge(out_index, n_finite);
  out_index.assign(n_finite, -1);
  for (auto fh = dt.finite_faces_begin(); fh != dt.finite_faces_end(); ++fh) {
    fh->info().index = -1;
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
    fh->info().index = static_cast<std::int32_t>(mesh.faces.size());
    Face face;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t place = fh->vertex(k)->info();
      if (out_index[place] < 0) {
        out_index[place] = static_cast<std::int32_t>(result.source_index.size());
        result.source_index.push_back(sorted_source[place]);
        normals_P.push_back(Vec3::Zero());
      }
      face[k] = static_cast<std::uint32_t>(out_index[place]);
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
      if (fh->info().index < 0) continue;
      for (int k = 0; k < 3; ++k) {
        const auto nb = fh->neighbor(k);
        if (!dt.is_infinite(nb) && nb->info().index >= 0) continue;
        border.push_back({static_cast<std::uint32_t>(out_index[fh->vertex(Delaunay::ccw(k))->info()]),
                          static_cast<std::uint32_t>(out_index[fh->vertex(Delaunay::cw(k))->info()])});
      }
    }
    stats.boundary_loops = count_edge_loops(border);
  }
  dt.clear();

  reserve_huge(mesh.vertices, result.source_index.size());
  mesh.vertices.resize(result.source_index.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) mesh.vertices[v] = cloud.points[result.source_index[v]];
  const Mat3 R_VP = R_PV.transpose();
  for (Vec3& normal : mesh.vertex_normals) normal = identity ? normal.normalized() : Vec3(R_VP * normal.normalized());

  stats.triangles = mesh.faces.size();
  stats.points_used = mesh.vertices.size();
  stats.points_dropped = stats.points_in - stats.points_used;
  return result;
}

}  // namespace aimpath::surface
