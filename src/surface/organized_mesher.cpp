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
  std::vector<double> range, inv_range;  // NaN and 0 where there is no point
  range.reserve(n);
  inv_range.reserve(n);
  std::size_t n_valid = 0;
  for (const Vec3& p : cloud.points) {
    const double r = p.allFinite() ? (p - options.p_VS).norm() : 0.0;
    const bool ok = r > 0.0;
    range.push_back(ok ? r : std::nan(""));
    inv_range.push_back(ok ? 1.0 / r : 0.0);
    n_valid += ok;
  }
  stats.points_invalid = n - n_valid;
  if (n_valid < 3) {
    throw ProcessingError("organized meshing: " + std::to_string(n_valid) + " valid points of " +
                          std::to_string(n) + ", need at least 3");
  }

  const double k2 = options.discontinuity_k * options.discontinuity_k;
  const bool limit_edge = options.max_edge.has_value();
  const double max2 = limit_edge ? *options.max_edge * *options.max_edge : 0.0;
  const bool sensor_at_origin = options.p_VS.isZero();
  auto no_step = [&](std::size_t a, std::size_t b) {
    // Squared both sides; the chord between the unit rays, |u_a − u_b| = 2 sin(θ/2) ≈ θ,
    // spares an acos per edge, and |u_a − u_b|² = 2 (1 − u_a·u_b) spares forming them.
    const double dr = range[a] - range[b];
    const double r = std::min(range[a], range[b]);
    const double cos_angle = sensor_at_origin ? cloud.points[a].dot(cloud.points[b]) * inv_range[a] * inv_range[b]
                                              : (cloud.points[a] - options.p_VS).dot(cloud.points[b] - options.p_VS) * inv_range[a] * inv_range[b];
    return !(dr * dr > k2 * r * r * 2.0 * std::max(0.0, 1.0 - cos_angle));
  };
  auto edge_ok = [&](std::size_t a, std::size_t b) {
    return no_step(a, b) && (!limit_edge || (cloud.points[a] - cloud.points[b]).squaredNorm() <= max2);
  };
  // The same for a cell's diagonal, whose squared length is known.
  auto diagonal_ok = [&](std::size_t a, std::size_t b, double length2) {
    return no_step(a, b) && (!limit_edge || length2 <= max2);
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
    // Every point of the face's plane gives the same side (n·(S − x) does not depend on
    // x in the plane): a corner will do for the centroid.
    Face face;
    if (normal.dot(options.p_VS - pa) >= 0.0) {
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

  // Per cell, which of its sides a kept face covers. A side is a border edge when exactly
  // one of the two cells on it covers it (the grid's outer sides have one cell), and a
  // cell's diagonal when only one face has it. Border edges are found as the cells are
  // made, from the coverage of the cell to the left and of the row above.
  enum : std::uint8_t { kTop = 1, kBottom = 2, kLeft = 4, kRight = 8 };
  const std::size_t cw = w - 1;
  const bool want_border = options.compute_boundary_loops;
  std::vector<std::uint8_t> row_above(cw, 0), this_row(cw, 0);
  std::vector<std::array<std::uint32_t, 2>> border;  // grid indices until renumbered
  auto add_border = [&](std::size_t a, std::size_t b) {
    border.push_back({static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)});
  };

  for (std::size_t row = 0; row + 1 < h; ++row) {
    std::uint8_t left_cell = 0;
    for (std::size_t col = 0; col + 1 < w; ++col) {
      const std::size_t i00 = row * w + col;
      const std::size_t i01 = i00 + 1;
      const std::size_t i10 = i00 + w;
      const std::size_t i11 = i10 + 1;
      const bool v00 = valid(i00), v01 = valid(i01), v10 = valid(i10), v11 = valid(i11);
      const int n_corners = v00 + v01 + v10 + v11;
      std::uint8_t cell = 0;
      if (n_corners >= 3) {
        const bool top = right_ok[i00], bottom = right_ok[i10], left = down_ok[i00], right = down_ok[i01];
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
            const bool diagonal = diagonal_ok(i00, i11, d0);
            if (try_face(i00, i10, i11, left && bottom && diagonal)) cover(kLeft | kBottom);
            if (try_face(i00, i11, i01, right && top && diagonal)) cover(kRight | kTop);
          } else {
            da = i01, db = i10;
            const bool diagonal = diagonal_ok(i01, i10, d1);
            if (try_face(i00, i10, i01, left && top && diagonal)) cover(kLeft | kTop);
            if (try_face(i01, i10, i11, bottom && right && diagonal)) cover(kBottom | kRight);
          }
        }
        if (want_border && diagonal_faces == 1) add_border(da, db);
      }
      if (want_border) {
        if (bool(cell & kTop) != bool(row_above[col] & kBottom)) add_border(i00, i01);
        if (bool(cell & kLeft) != bool(left_cell & kRight)) add_border(i00, i10);
        if (col + 2 == w && (cell & kRight)) add_border(i01, i11);
        if (row + 2 == h && (cell & kBottom)) add_border(i10, i11);
      }
      this_row[col] = cell;
      left_cell = cell;
    }
    std::swap(row_above, this_row);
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
  if (want_border) {
    for (auto& edge : border) edge = {static_cast<std::uint32_t>(out_index[edge[0]]), static_cast<std::uint32_t>(out_index[edge[1]])};
    stats.boundary_loops = count_edge_loops(border);
  }
  return result;
}

}  // namespace aimpath::surface
