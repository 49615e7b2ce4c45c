#include "aimpath/surface/organized_mesher.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/surface/mesh_ops.hpp"
#include "aimpath/surface/topology.hpp"
#include "mesh_detail.hpp"

// The cell loop's helpers are lambdas called from several places: inlined, the compiler
// keeps the corners in registers instead of passing them through a call.
#define AIMPATH_INLINE __attribute__((always_inline))

namespace aimpath::surface {
namespace {

void check_options(const OrganizedMeshOptions& options) {
  detail::require_positive("--discontinuity", options.discontinuity_k);
  detail::require_positive("--max-edge", options.max_edge);
  if (!options.p_VS.allFinite()) throw InputError("--sensor: must be finite");
}

// What the cell pass needs of one grid row. The cells are made row by row, so only two
// rows are held at a time: the scratch memory is O(width), and the only memory the mesher
// touches in proportion to the grid is its output.
struct Row {
  const Vec3* p = nullptr;               // the row's points
  std::uint32_t first = 0;               // grid index of its first place
  std::vector<double> range;             // from the sensor; NaN where there is no point
  std::vector<std::uint8_t> right_ok;    // edge (c, c + 1) has valid ends and no depth step
  std::vector<double> right_length2;     // its squared length (where right_ok)
  std::vector<std::int32_t> out;         // output vertex, -1 until a face uses the place
  std::vector<Vec3> normal_sum;          // the place's faces' normals, summed

  explicit Row(std::size_t w) : range(w), right_ok(w, 0), right_length2(w, 0.0), out(w), normal_sum(w) {}
  bool valid(std::size_t c) const { return !std::isnan(range[c]); }
};

// The body of mesh_organized. The output arrays keep their size from the call before and
// are only grown to what this grid could need, then cut to what it used: a stream of pings
// writes its output once instead of clearing, zero-filling and writing it (each array is
// several megabytes). Leaves result to be cleared by the caller when it throws.
void mesh_into(const PointCloud& cloud, const OrganizedMeshOptions& options, MeshResult& result) {
  MeshStats& stats = result.stats;
  TriangleMesh& mesh = result.mesh;
  stats = MeshStats{};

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
  if (w == 0) throw ProcessingError("organized meshing: 0 valid points of 0, need at least 3");

  stats.method = MeshMethod::kOrganized;
  stats.points_in = cloud.size();
  stats.max_edge = options.max_edge.value_or(0.0);
  const std::size_t n = cloud.size();

  const double k2 = options.discontinuity_k * options.discontinuity_k;
  const bool limit_edge = options.max_edge.has_value();
  const double max2 = limit_edge ? *options.max_edge * *options.max_edge : 0.0;
  const Vec3 p_VS = options.p_VS;
  const bool sensor_at_origin = p_VS.isZero();
  // Edge a–b (place ca of row A, cb of row B, both valid) crosses no depth step. Squared
  // both sides; the chord between the unit rays, |u_a − u_b| = 2 sin(θ/2) ≈ θ, spares an
  // acos per edge, and |u_a − u_b|² = 2 (1 − u_a·u_b) = 2 (r_a r_b − a·b) / (r_a r_b)
  // spares forming them; both sides times r_a r_b (> 0) spares the division.
  auto no_step = [&](const Row& A, std::size_t ca, const Row& B, std::size_t cb) {
    const double ra = A.range[ca], rb = B.range[cb];
    const double dr = ra - rb;
    const double r = std::min(ra, rb);
    const Vec3& pa = A.p[ca];
    const Vec3& pb = B.p[cb];
    const double dot = sensor_at_origin ? pa.dot(pb) : (pa - p_VS).dot(pb - p_VS);
    const double rr = ra * rb;
    return !(dr * dr * rr > k2 * r * r * 2.0 * std::max(0.0, rr - dot));
  };
  // Its squared length is computed once per edge: the faces' degeneracy test needs it too.
  auto edge_ok = [&](const Row& A, std::size_t ca, const Row& B, std::size_t cb, double length2) {
    return no_step(A, ca, B, cb) && (!limit_edge || length2 <= max2);
  };
  auto length2 = [](const Vec3& a, const Vec3& b) {
    const double dx = b.x() - a.x(), dy = b.y() - a.y(), dz = b.z() - a.z();
    return dx * dx + dy * dy + dz * dz;
  };

  // Ranges (rays are rebuilt from them: less memory to touch than unit rays; a point at the
  // sensor origin has no ray) and the right edges of grid row g, into R.
  std::size_t n_valid = 0;
  auto load = [&](Row& R, std::size_t g) {
    R.first = static_cast<std::uint32_t>(g * w);
    R.p = cloud.points.data() + R.first;
    // Without branches, so that the square roots of neighbouring places overlap.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t c = 0; c < w; ++c) {
      const double* p = R.p[c].data();
      const bool finite = std::isfinite(p[0]) & std::isfinite(p[1]) & std::isfinite(p[2]);
      const double dx = p[0] - p_VS.x(), dy = p[1] - p_VS.y(), dz = p[2] - p_VS.z();
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const bool ok = finite & (r > 0.0);
      R.range[c] = ok ? r : nan;
      R.out[c] = -1;
      R.normal_sum[c].setZero();
      n_valid += ok;
    }
    for (std::size_t c = 0; c + 1 < w; ++c) {
      if (!R.valid(c) || !R.valid(c + 1)) {
        R.right_ok[c] = false;
        continue;
      }
      R.right_length2[c] = length2(R.p[c], R.p[c + 1]);
      R.right_ok[c] = edge_ok(R, c, R, c + 1, R.right_length2[c]);
    }
  };

  // Output vertices are numbered as faces first use them (grid order, so coherent). The
  // output arrays are sized for every point and cell and cut to the used ones at the end.
  auto grow = [](auto& array, std::size_t size) {
    if (array.size() < size) array.resize(size);
  };
  grow(mesh.faces, 2 * (w - 1) * (h - 1));
  grow(mesh.vertices, n);
  grow(result.source_index, n);
  // Vertex normals are summed as faces are made (area-weighted: the unnormalized cross
  // product) in the rows' scratch, sparing a second pass over the faces, and each is
  // written once, when its row is finished.
  std::vector<Vec3>& normals = mesh.vertex_normals;
  grow(normals, n);
  std::uint32_t n_used = 0;
  Face* const faces = mesh.faces.data();
  std::size_t n_faces = 0;
  // Counted in locals: the compiler cannot keep a count in a register across the stores
  // to the output when the count lives in result too.
  std::size_t dropped_long_edges = 0, dropped_degenerate = 0;
  auto out = [&, vertices = mesh.vertices.data(), source = result.source_index.data()](Row& R, std::size_t c) AIMPATH_INLINE {
    std::int32_t& index = R.out[c];
    if (index < 0) {
      index = static_cast<std::int32_t>(n_used);
      vertices[n_used] = R.p[c];
      source[n_used] = R.first + static_cast<std::uint32_t>(c);
      ++n_used;
    }
    return static_cast<std::uint32_t>(index);
  };
  // Takes the three edge tests (each grid edge is tested once, for both cells on it) and
  // the longest edge's squared length.
  auto try_face = [&](Row& A, std::size_t ca, Row& B, std::size_t cb, Row& C, std::size_t cc, bool edges_ok,
                      double longest2) AIMPATH_INLINE {
    if (!edges_ok) {
      ++dropped_long_edges;
      return false;
    }
    // In scalars: Eigen's 3-vectors here compile to more shuffles than arithmetic.
    const double* a = A.p[ca].data();
    const double* b = B.p[cb].data();
    const double* c = C.p[cc].data();
    const double abx = b[0] - a[0], aby = b[1] - a[1], abz = b[2] - a[2];
    const double acx = c[0] - a[0], acy = c[1] - a[1], acz = c[2] - a[2];
    double nx = aby * acz - abz * acy, ny = abz * acx - abx * acz, nz = abx * acy - aby * acx;
    // detail::degenerate_by_edges, unrolled.
    if (!(nx * nx + ny * ny + nz * nz > kDegenerateRelativeArea * kDegenerateRelativeArea * longest2 * longest2)) {
      ++dropped_degenerate;
      return false;
    }
    // Grid order says nothing about which side the sensor is on: wind each face by it.
    // Every point of the face's plane gives the same side (n·(S − x) does not depend on
    // x in the plane): a corner will do for the centroid.
    Face face;
    if (nx * (p_VS.x() - a[0]) + ny * (p_VS.y() - a[1]) + nz * (p_VS.z() - a[2]) >= 0.0) {
      face = {out(A, ca), out(B, cb), out(C, cc)};
    } else {
      face = {out(A, ca), out(C, cc), out(B, cb)};
      nx = -nx, ny = -ny, nz = -nz;
    }
    faces[n_faces++] = face;
    for (auto [R, c] : {std::pair{&A, ca}, std::pair{&B, cb}, std::pair{&C, cc}}) {
      double* sum = R->normal_sum[c].data();
      sum[0] += nx, sum[1] += ny, sum[2] += nz;
    }
    return true;
  };

  // Per cell, which of its sides a kept face covers. A side is a border edge when exactly
  // one of the two cells on it covers it (the grid's outer sides have one cell), and a
  // cell's diagonal when only one face has it. Border edges are found as the cells are
  // made, from the coverage of the cell to the left and of the row above; both their ends
  // are vertices of a kept face by then.
  enum : std::uint8_t { kTop = 1, kBottom = 2, kLeft = 4, kRight = 8 };
  const std::size_t cw = w - 1;
  const bool want_border = options.compute_boundary_loops;
  std::vector<std::uint8_t> row_above(cw, 0), this_row(cw, 0), down_ok(w, 0);
  std::vector<double> down_length2(w, 0.0);
  std::vector<std::array<std::uint32_t, 2>> border;  // output vertex indices
  auto add_border = [&](const Row& A, std::size_t ca, const Row& B, std::size_t cb) {
    assert(A.out[ca] >= 0 && B.out[cb] >= 0);
    border.push_back({static_cast<std::uint32_t>(A.out[ca]), static_cast<std::uint32_t>(B.out[cb])});
  };

  // A grid row's vertices are complete once the cells below it are made: their normal
  // sums become the output's unit normals then (a zero sum, from faces that cancel, stays
  // zero).
  auto retire = [&](const Row& R) {
    for (std::size_t c = 0; c < w; ++c) {
      if (R.out[c] < 0) continue;
      const double* sum = R.normal_sum[c].data();
      double* normal = normals[static_cast<std::size_t>(R.out[c])].data();
      const double length2 = sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2];
      const double scale = length2 > 0.0 ? 1.0 / std::sqrt(length2) : 0.0;
      normal[0] = sum[0] * scale, normal[1] = sum[1] * scale, normal[2] = sum[2] * scale;
    }
  };

  std::array<Row, 2> rows{Row(w), Row(w)};
  load(rows[0], 0);
  for (std::size_t row = 0; row + 1 < h; ++row) {
    Row& top = rows[row & 1];
    Row& bot = rows[(row + 1) & 1];
    load(bot, row + 1);
    for (std::size_t c = 0; c < w; ++c) {
      if (!top.valid(c) || !bot.valid(c)) {
        down_ok[c] = false;
        continue;
      }
      down_length2[c] = length2(top.p[c], bot.p[c]);
      down_ok[c] = edge_ok(top, c, bot, c, down_length2[c]);
    }

    std::uint8_t left_cell = 0;
    for (std::size_t c0 = 0; c0 + 1 < w; ++c0) {
      const std::size_t c1 = c0 + 1;
      // Corners: 00 = (top, c0), 01 = (top, c1), 10 = (bot, c0), 11 = (bot, c1).
      const bool v00 = top.valid(c0), v01 = top.valid(c1), v10 = bot.valid(c0), v11 = bot.valid(c1);
      const int n_corners = v00 + v01 + v10 + v11;
      std::uint8_t cell = 0;
      if (n_corners >= 3) {
        const bool top_ok = top.right_ok[c0], bottom_ok = bot.right_ok[c0], left_ok = down_ok[c0],
                   right_ok = down_ok[c1];
        const double top2 = top.right_length2[c0], bottom2 = bot.right_length2[c0], left2 = down_length2[c0],
                     right2 = down_length2[c1];
        bool main_diagonal = false;  // 00–11, else 01–10
        int diagonal_faces = 0;
        auto cover = [&](std::uint8_t sides) {
          cell |= sides;
          ++diagonal_faces;
        };
        if (n_corners == 3) {
          if (!v00) {
            const double d1 = length2(top.p[c1], bot.p[c0]);
            if (try_face(top, c1, bot, c0, bot, c1, bottom_ok && right_ok && edge_ok(top, c1, bot, c0, d1),
                         std::max({bottom2, right2, d1}))) {
              cover(kBottom | kRight);
            }
          } else if (!v01) {
            main_diagonal = true;
            const double d0 = length2(top.p[c0], bot.p[c1]);
            if (try_face(top, c0, bot, c0, bot, c1, left_ok && bottom_ok && edge_ok(top, c0, bot, c1, d0),
                         std::max({left2, bottom2, d0}))) {
              cover(kLeft | kBottom);
            }
          } else if (!v10) {
            main_diagonal = true;
            const double d0 = length2(top.p[c0], bot.p[c1]);
            if (try_face(top, c0, bot, c1, top, c1, top_ok && right_ok && edge_ok(top, c0, bot, c1, d0),
                         std::max({top2, right2, d0}))) {
              cover(kTop | kRight);
            }
          } else {
            const double d1 = length2(top.p[c1], bot.p[c0]);
            if (try_face(top, c0, bot, c0, top, c1, top_ok && left_ok && edge_ok(top, c1, bot, c0, d1),
                         std::max({top2, left2, d1}))) {
              cover(kTop | kLeft);
            }
          }
        } else {
          // The shorter diagonal gives the better-shaped pair (and follows a ridge or a
          // trough instead of cutting across it).
          const double d0 = length2(top.p[c0], bot.p[c1]);
          const double d1 = length2(top.p[c1], bot.p[c0]);
          if (d0 <= d1) {
            main_diagonal = true;
            const bool diagonal = edge_ok(top, c0, bot, c1, d0);
            if (try_face(top, c0, bot, c0, bot, c1, left_ok && bottom_ok && diagonal, std::max({left2, bottom2, d0}))) {
              cover(kLeft | kBottom);
            }
            if (try_face(top, c0, bot, c1, top, c1, right_ok && top_ok && diagonal, std::max({right2, top2, d0}))) {
              cover(kRight | kTop);
            }
          } else {
            const bool diagonal = edge_ok(top, c1, bot, c0, d1);
            if (try_face(top, c0, bot, c0, top, c1, left_ok && top_ok && diagonal, std::max({left2, top2, d1}))) {
              cover(kLeft | kTop);
            }
            if (try_face(top, c1, bot, c0, bot, c1, bottom_ok && right_ok && diagonal, std::max({bottom2, right2, d1}))) {
              cover(kBottom | kRight);
            }
          }
        }
        if (want_border && diagonal_faces == 1) {
          if (main_diagonal) {
            add_border(top, c0, bot, c1);
          } else {
            add_border(top, c1, bot, c0);
          }
        }
      }
      if (want_border) {
        if (bool(cell & kTop) != bool(row_above[c0] & kBottom)) add_border(top, c0, top, c1);
        if (bool(cell & kLeft) != bool(left_cell & kRight)) add_border(top, c0, bot, c0);
        if (c1 + 1 == w && (cell & kRight)) add_border(top, c1, bot, c1);
        if (row + 2 == h && (cell & kBottom)) add_border(bot, c0, bot, c1);
      }
      this_row[c0] = cell;
      left_cell = cell;
    }
    std::swap(row_above, this_row);
    retire(top);
  }
  retire(rows[(h - 1) & 1]);
  mesh.faces.resize(n_faces);
  mesh.vertices.resize(n_used);
  normals.resize(n_used);
  result.source_index.resize(n_used);
  stats.points_invalid = n - n_valid;
  stats.dropped_long_edges = dropped_long_edges;
  stats.dropped_degenerate = dropped_degenerate;
  if (n_valid < 3) {
    throw ProcessingError("organized meshing: " + std::to_string(n_valid) + " valid points of " +
                          std::to_string(n) + ", need at least 3");
  }
  if (mesh.faces.empty()) {
    throw ProcessingError("organized meshing: no triangle survives (" + std::to_string(n_valid) +
                          " valid points; every cell has an invalid corner, a depth step or a long edge)");
  }

  stats.triangles = mesh.faces.size();
  stats.points_used = mesh.vertices.size();
  stats.points_dropped = stats.points_in - stats.points_used;
  if (want_border) stats.boundary_loops = count_edge_loops(border);
}

}  // namespace

void mesh_organized(const PointCloud& cloud, const OrganizedMeshOptions& options, MeshResult& result) {
  try {
    mesh_into(cloud, options, result);
  } catch (...) {
    result.mesh.vertices.clear();
    result.mesh.faces.clear();
    result.mesh.vertex_normals.clear();
    result.source_index.clear();
    throw;
  }
}

MeshResult mesh_organized(const PointCloud& cloud, const OrganizedMeshOptions& options) {
  MeshResult result;
  mesh_organized(cloud, options, result);
  return result;
}

}  // namespace aimpath::surface

#undef AIMPATH_INLINE
