#include "aimpath/surface/organized_mesher.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/surface/mesh_ops.hpp"
#include "aimpath/surface/topology.hpp"
#include "mesh_detail.hpp"

namespace aimpath::surface {
namespace {

void check_options(const OrganizedMeshOptions& options) {
  detail::require_positive("--discontinuity", options.discontinuity_k);
  detail::require_positive("--max-edge", options.max_edge);
  if (!options.p_VS.allFinite()) throw InputError("--sensor: must be finite");
}

}  // namespace

MeshResult mesh_organized(const PointCloud& cloud, const OrganizedMeshOptions& options) {
  check_options(options);
  if (!cloud.organized()) {
    throw InputError("organized meshing: cloud is not organized (height " + std::to_string(cloud.height) + ")");
  }
  const std::size_t w = cloud.width;
  const std::size_t h = cloud.height;
  if (w * h != cloud.size()) {
    throw InputError("organized meshing: width × height = " + std::to_string(w) + " × " + std::to_string(h) +
                     " but the cloud has " + std::to_string(cloud.size()) + " points");
  }
  if (cloud.size() >= UINT32_MAX) throw InputError("organized meshing: more than 2^32 points");

  MeshResult result;
  MeshStats& stats = result.stats;
  stats.method = MeshMethod::kOrganized;
  stats.points_in = cloud.size();
  stats.max_edge = options.max_edge.value_or(0.0);

  // Range and its inverse per grid place (rays are rebuilt from them: less memory to
  // touch than storing unit rays); a point at the sensor origin has no ray.
  const std::size_t n = cloud.size();
  std::vector<double> range(n, std::nan(""));
  std::vector<double> inv_range(n, 0.0);
  std::size_t n_valid = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const double r = (p - options.p_VS).norm();
    if (!(r > 0.0)) continue;
    range[i] = r;
    inv_range[i] = 1.0 / r;
    ++n_valid;
  }
  stats.points_invalid = n - n_valid;
  if (n_valid < 3) {
    throw ProcessingError("organized meshing: " + std::to_string(n_valid) + " valid points of " +
                          std::to_string(n) + ", need at least 3");
  }

  const double k2 = options.discontinuity_k * options.discontinuity_k;
  const bool limit_edge = options.max_edge.has_value();
  const double max2 = limit_edge ? *options.max_edge * *options.max_edge : 0.0;
  auto edge_ok = [&](std::size_t a, std::size_t b) {
    // Squared both sides; |u_a − u_b| = 2 sin(θ/2) ≈ θ spares an acos per edge.
    const double dr = range[a] - range[b];
    const double r = std::min(range[a], range[b]);
    const Vec3 chord = (cloud.points[a] - options.p_VS) * inv_range[a] - (cloud.points[b] - options.p_VS) * inv_range[b];
    if (dr * dr > k2 * r * r * chord.squaredNorm()) return false;
    return !limit_edge || (cloud.points[a] - cloud.points[b]).squaredNorm() <= max2;
  };
  auto valid = [&](std::size_t i) { return !std::isnan(range[i]); };

  // Output vertices are numbered as faces first use them (grid order, so coherent).
  TriangleMesh& mesh = result.mesh;
  mesh.faces.reserve(2 * (w - 1) * (h - 1));
  std::vector<std::int32_t> out_index(n, -1);
  result.source_index.reserve(n_valid);
  // Vertex normals are summed as faces are made (area-weighted: the unnormalized cross
  // product), sparing a second pass over the faces.
  std::vector<Vec3>& normals = mesh.vertex_normals;
  normals.reserve(n_valid);
  auto out = [&](std::size_t i) {
    if (out_index[i] < 0) {
      out_index[i] = static_cast<std::int32_t>(result.source_index.size());
      result.source_index.push_back(static_cast<std::uint32_t>(i));
      normals.push_back(Vec3::Zero());
    }
    return static_cast<std::uint32_t>(out_index[i]);
  };
  // Takes the three edge tests (each grid edge is tested once, for both cells on it).
  auto try_face = [&](std::size_t a, std::size_t b, std::size_t c, bool edges_ok) {
    if (!edges_ok) {
      ++stats.dropped_long_edges;
      return false;
    }
    const Vec3& pa = cloud.points[a];
    const Vec3& pb = cloud.points[b];
    const Vec3& pc = cloud.points[c];
    const Vec3 ab = pb - pa;
    const Vec3 ac = pc - pa;
    Vec3 normal = ab.cross(ac);
    if (detail::degenerate_by_edges(ab, ac, pc - pb, normal)) {
      ++stats.dropped_degenerate;
      return false;
    }
    // Grid order says nothing about which side the sensor is on: wind each face by it.
    const Vec3 to_sensor = options.p_VS - (pa + pb + pc) / 3.0;
    Face face;
    if (normal.dot(to_sensor) >= 0.0) {
      face = {out(a), out(b), out(c)};
    } else {
      face = {out(a), out(c), out(b)};
      normal = -normal;
    }
    mesh.faces.push_back(face);
    for (std::uint32_t v : face) normals[v] += normal;
    return true;
  };

  // Grid edges to the right (i, i+1) and down (i, i+w): valid ends and no discontinuity.
  std::vector<std::uint8_t> right_ok(n, 0), down_ok(n, 0);
  for (std::size_t row = 0; row < h; ++row) {
    for (std::size_t col = 0; col < w; ++col) {
      const std::size_t i = row * w + col;
      if (!valid(i)) continue;
      if (col + 1 < w && valid(i + 1)) right_ok[i] = edge_ok(i, i + 1);
      if (row + 1 < h && valid(i + w)) down_ok[i] = edge_ok(i, i + w);
    }
  }

  // Per cell, which of its sides a kept face covers (a border edge is a covered side
  // whose neighbouring cell does not cover it) and its diagonal when only one face has it.
  enum : std::uint8_t { kTop = 1, kBottom = 2, kLeft = 4, kRight = 8 };
  const std::size_t cw = w - 1;
  std::vector<std::uint8_t> covered(cw * (h - 1), 0);
  std::vector<std::array<std::uint32_t, 2>> border;  // grid indices until renumbered

  for (std::size_t row = 0; row + 1 < h; ++row) {
    for (std::size_t col = 0; col + 1 < w; ++col) {
      const std::size_t i00 = row * w + col;
      const std::size_t i01 = i00 + 1;
      const std::size_t i10 = i00 + w;
      const std::size_t i11 = i10 + 1;
      const bool v00 = valid(i00), v01 = valid(i01), v10 = valid(i10), v11 = valid(i11);
      const int n_corners = v00 + v01 + v10 + v11;
      if (n_corners < 3) continue;
      const bool top = right_ok[i00], bottom = right_ok[i10], left = down_ok[i00], right = down_ok[i01];
      std::uint8_t& cell = covered[row * cw + col];
      std::size_t da = 0, db = 0;  // the cell's diagonal
      int diagonal_faces = 0;
      auto cover = [&](std::uint8_t sides) {
        cell |= sides;
        ++diagonal_faces;
      };
      if (n_corners == 3) {
        if (!v00) {
          da = i01, db = i10;
          if (try_face(i01, i10, i11, bottom && right && edge_ok(i01, i10))) cover(kBottom | kRight);
        } else if (!v01) {
          da = i00, db = i11;
          if (try_face(i00, i10, i11, left && bottom && edge_ok(i00, i11))) cover(kLeft | kBottom);
        } else if (!v10) {
          da = i00, db = i11;
          if (try_face(i00, i11, i01, top && right && edge_ok(i00, i11))) cover(kTop | kRight);
        } else {
          da = i01, db = i10;
          if (try_face(i00, i10, i01, top && left && edge_ok(i01, i10))) cover(kTop | kLeft);
        }
      } else {
        // The shorter diagonal gives the better-shaped pair (and follows a ridge or a
        // trough instead of cutting across it).
        const double d0 = (cloud.points[i00] - cloud.points[i11]).squaredNorm();
        const double d1 = (cloud.points[i01] - cloud.points[i10]).squaredNorm();
        if (d0 <= d1) {
          da = i00, db = i11;
          const bool diagonal = edge_ok(i00, i11);
          if (try_face(i00, i10, i11, left && bottom && diagonal)) cover(kLeft | kBottom);
          if (try_face(i00, i11, i01, right && top && diagonal)) cover(kRight | kTop);
        } else {
          da = i01, db = i10;
          const bool diagonal = edge_ok(i01, i10);
          if (try_face(i00, i10, i01, left && top && diagonal)) cover(kLeft | kTop);
          if (try_face(i01, i10, i11, bottom && right && diagonal)) cover(kBottom | kRight);
        }
      }
      if (diagonal_faces == 1) border.push_back({static_cast<std::uint32_t>(da), static_cast<std::uint32_t>(db)});
    }
  }
  if (mesh.faces.empty()) {
    throw ProcessingError("organized meshing: no triangle survives (" + std::to_string(n_valid) +
                          " valid points; every cell has an invalid corner, a depth step or a long edge)");
  }

  mesh.vertices.resize(result.source_index.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) mesh.vertices[v] = cloud.points[result.source_index[v]];
  for (Vec3& normal : normals) normal.normalize();  // Eigen leaves a zero sum (faces that cancel) at zero

  stats.triangles = mesh.faces.size();
  stats.points_used = mesh.vertices.size();
  stats.points_dropped = stats.points_in - stats.points_used;
  if (options.compute_boundary_loops) {
    for (std::size_t row = 0; row + 1 < h; ++row) {
      for (std::size_t col = 0; col + 1 < w; ++col) {
        const std::uint8_t cell = covered[row * cw + col];
        if (!cell) continue;
        const auto i00 = static_cast<std::uint32_t>(row * w + col);
        const auto i01 = i00 + 1, i10 = static_cast<std::uint32_t>(i00 + w), i11 = i10 + 1;
        if ((cell & kTop) && !(row > 0 && (covered[(row - 1) * cw + col] & kBottom))) border.push_back({i00, i01});
        if ((cell & kBottom) && !(row + 2 < h && (covered[(row + 1) * cw + col] & kTop))) border.push_back({i10, i11});
        if ((cell & kLeft) && !(col > 0 && (covered[row * cw + col - 1] & kRight))) border.push_back({i00, i10});
        if ((cell & kRight) && !(col + 2 < w && (covered[row * cw + col + 1] & kLeft))) border.push_back({i01, i11});
      }
    }
    for (auto& edge : border) edge = {static_cast<std::uint32_t>(out_index[edge[0]]), static_cast<std::uint32_t>(out_index[edge[1]])};
    stats.boundary_loops = count_edge_loops(border);
  }
  return result;
}

}  // namespace aimpath::surface
