// Edge -> face adjacency by sorting half-edges on their undirected vertex pair.
#include "aimpath/surface/topology.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include "aimpath/core/error.hpp"
#include "mesh_detail.hpp"

namespace aimpath::surface {
MeshTopology build_topology(const TriangleMesh& mesh) {
  const std::size_t n_faces = mesh.faces.size();
  const std::size_t n_vertices = mesh.vertices.size();
  MeshTopology topology;
  topology.neighbour.assign(n_faces, {kNoFace, kNoFace, kNoFace});
  if (n_faces >= static_cast<std::size_t>(INT32_MAX)) {
    throw InputError("build_topology: " + std::to_string(n_faces) + " faces, at most 2^31 - 1 supported");
  }

  // Faces around each vertex (CSR, a counting sort): the faces across an edge a–b are
  // among the few around a. Linear in the mesh size and cache-friendly, unlike a sort
  // of all half-edges.
  std::vector<std::uint32_t> start(n_vertices + 1, 0);
  for (std::size_t f = 0; f < n_faces; ++f) {
    for (std::uint32_t v : mesh.faces[f]) {
      if (v >= n_vertices) {
        throw InputError("build_topology: face " + std::to_string(f) + ": vertex " + std::to_string(v) +
                         " out of range (" + std::to_string(n_vertices) + " vertices)");
      }
      ++start[v + 1];
    }
  }
  for (std::size_t v = 0; v < n_vertices; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> around(start.back());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < n_faces; ++f) {
      for (std::uint32_t v : mesh.faces[f]) around[fill[v]++] = static_cast<std::uint32_t>(f);
    }
  }

  for (std::size_t f = 0; f < n_faces; ++f) {
    const Face& face = mesh.faces[f];
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = face[e];
      const std::uint32_t b = face[(e + 1) % 3];
      if (a == b) continue;  // a repeated index has no edge to share
      // Exactly one other face on the edge makes a manifold link; none is a border; two
      // or more is non-manifold and links none (a transect cannot choose a sheet).
      const std::uint32_t scan = start[a + 1] - start[a] <= start[b + 1] - start[b] ? a : b;
      const std::uint32_t other = scan == a ? b : a;
      std::int32_t found = kNoFace;
      int count = 0;
      for (std::uint32_t k = start[scan]; k < start[scan + 1]; ++k) {
        const std::uint32_t g = around[k];
        if (g == f) continue;
        const Face& h = mesh.faces[g];
        if (h[0] == other || h[1] == other || h[2] == other) {
          found = static_cast<std::int32_t>(g);
          ++count;
        }
      }
      if (count == 1) topology.neighbour[f][e] = found;
    }
  }
  return topology;
}

std::size_t count_boundary_loops(const TriangleMesh& mesh, const MeshTopology& topology) {
  if (topology.neighbour.size() != mesh.faces.size()) {
    throw InputError("count_boundary_loops: topology has " + std::to_string(topology.neighbour.size()) +
                     " faces, mesh has " + std::to_string(mesh.faces.size()) +
                     " (build_topology on this mesh first)");
  }
  std::vector<std::array<std::uint32_t, 2>> border;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int e = 0; e < 3; ++e) {
      if (topology.neighbour[f][e] == kNoFace) border.push_back({mesh.faces[f][e], mesh.faces[f][(e + 1) % 3]});
    }
  }
  return count_edge_loops(border);
}

std::size_t count_edge_loops(const std::vector<std::array<std::uint32_t, 2>>& edges) {
  if (edges.empty()) return 0;
  // Connected components of the edge graph (union-find over the edges' vertices): unlike
  // a walk, independent of the edges' order where loops touch at a vertex. Vertices get
  // compact ids from a flat open-addressing table (linear probing, at most half full): no
  // allocation per vertex, as a node-based map would make.
  std::size_t capacity = 16;
  while (capacity < 4 * edges.size()) capacity *= 2;
  constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> key(capacity, kEmpty), value(capacity);
  std::uint32_t next_id = 0;
  auto id_of = [&](std::uint32_t v) {
    const std::size_t mask = capacity - 1;
    for (std::size_t i = (static_cast<std::uint64_t>(v) * 0x9E3779B97F4A7C15ULL) >> 32 & mask;; i = (i + 1) & mask) {
      if (key[i] == v) return value[i];
      if (key[i] == kEmpty) {
        key[i] = v;
        return value[i] = next_id++;
      }
    }
  };
  std::vector<std::uint32_t> parent;
  parent.reserve(2 * edges.size());
  auto find = [&parent](std::uint32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  std::size_t components = 0;
  auto node = [&](std::uint32_t v) {
    const std::uint32_t id = id_of(v);
    if (id == parent.size()) {  // first sight: a component of its own
      parent.push_back(id);
      ++components;
    }
    return id;
  };
  for (const auto& [a, b] : edges) {
    const std::uint32_t ra = find(node(a)), rb = find(node(b));
    if (ra != rb) {
      parent[ra] = rb;
      --components;
    }
  }
  return components;
}

std::size_t weld_vertices(TriangleMesh& mesh, double tolerance) {
  detail::require_positive("weld_vertices: tolerance", tolerance);
  const std::size_t n = mesh.vertices.size();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (std::uint32_t v : mesh.faces[f]) {
      if (v >= n) {
        throw InputError("weld_vertices: face " + std::to_string(f) + ": vertex " + std::to_string(v) +
                         " out of range (" + std::to_string(n) + " vertices)");
      }
    }
  }
  // Grid hash with cells of edge 2 × tolerance: a partner within tolerance lies, along
  // each axis, in the vertex's own cell or the neighbour on the nearer side, so in one of
  // 8 cells. The table is flat (open addressing, linear probing, at most half full) and
  // holds per cell its newest representative, whose own position gives the cell's key;
  // representatives sharing a cell are chained. No allocation per vertex.
  const double inv = 1.0 / (2.0 * tolerance);
  const double tol2 = tolerance * tolerance;
  constexpr double kMaxCell = 4.0e18;  // beyond this the cell index would overflow int64
  using Cell = std::array<std::int64_t, 3>;
  const auto cell_of = [inv](const Vec3& p) {
    return Cell{static_cast<std::int64_t>(std::floor(p.x() * inv)), static_cast<std::int64_t>(std::floor(p.y() * inv)),
                static_cast<std::int64_t>(std::floor(p.z() * inv))};
  };
  const auto hash = [](const Cell& c) {
    std::uint64_t h = static_cast<std::uint64_t>(c[0]) * 0x9E3779B97F4A7C15ULL;
    h ^= static_cast<std::uint64_t>(c[1]) * 0xC2B2AE3D27D4EB4FULL + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(c[2]) * 0x165667B19E3779F9ULL + (h << 6) + (h >> 2);
    return h ^ (h >> 29);
  };
  constexpr std::uint32_t kEmpty = UINT32_MAX;
  std::size_t capacity = 16;
  while (capacity < 2 * n) capacity *= 2;
  const std::size_t mask = capacity - 1;
  std::vector<std::uint32_t> table(capacity, kEmpty);  // slot -> newest representative
  std::vector<std::uint32_t> next_in_cell;  // chain of representatives sharing a cell
  next_in_cell.reserve(n);
  std::vector<std::uint32_t> rep_vertex;  // compact id -> original vertex
  rep_vertex.reserve(n);
  std::vector<std::uint32_t> new_index(n);
  // The slot of cell c: where its representatives are, or the empty slot it would take.
  const auto slot_of = [&](const Cell& c) {
    for (std::size_t i = hash(c) & mask;; i = (i + 1) & mask) {
      if (table[i] == kEmpty || cell_of(mesh.vertices[rep_vertex[table[i]]]) == c) return i;
    }
  };
  const auto hashable = [](const Vec3& p, const Vec3& scaled) {
    return p.allFinite() && scaled.cwiseAbs().maxCoeff() < kMaxCell;
  };

  for (std::uint32_t v = 0; v < n; ++v) {
    const Vec3& p = mesh.vertices[v];
    const Vec3 scaled = p * inv;
    const bool in_grid = hashable(p, scaled);
    std::uint32_t found = UINT32_MAX;
    Cell cell{};
    if (in_grid) {
      cell = cell_of(p);
      Cell side{};
      for (int k = 0; k < 3; ++k) side[k] = scaled[k] - static_cast<double>(cell[k]) < 0.5 ? -1 : 1;
      for (int corner = 0; corner < 8 && found == UINT32_MAX; ++corner) {
        const Cell c{cell[0] + ((corner & 1) ? side[0] : 0), cell[1] + ((corner & 2) ? side[1] : 0),
                     cell[2] + ((corner & 4) ? side[2] : 0)};
        const std::size_t slot = slot_of(c);
        for (std::uint32_t r = table[slot]; r != UINT32_MAX; r = next_in_cell[r]) {
          if ((mesh.vertices[rep_vertex[r]] - p).squaredNorm() <= tol2) {
            found = r;
            break;
          }
        }
      }
    }
    if (found != UINT32_MAX) {
      new_index[v] = found;
      continue;
    }
    const auto r = static_cast<std::uint32_t>(rep_vertex.size());
    rep_vertex.push_back(v);
    next_in_cell.push_back(UINT32_MAX);
    if (in_grid) {
      const std::size_t slot = slot_of(cell);
      next_in_cell[r] = table[slot];
      table[slot] = r;
    }
    new_index[v] = r;
  }

  const std::size_t merged = n - rep_vertex.size();
  if (merged == 0) return 0;

  std::vector<Vec3> vertices(rep_vertex.size());
  for (std::size_t r = 0; r < rep_vertex.size(); ++r) vertices[r] = mesh.vertices[rep_vertex[r]];
  if (mesh.vertex_normals.size() == n) {
    std::vector<Vec3> normals(rep_vertex.size());
    for (std::size_t r = 0; r < rep_vertex.size(); ++r) normals[r] = mesh.vertex_normals[rep_vertex[r]];
    mesh.vertex_normals = std::move(normals);
  }
  mesh.vertices = std::move(vertices);

  std::size_t kept = 0;
  for (const Face& face : mesh.faces) {
    const Face welded{new_index[face[0]], new_index[face[1]], new_index[face[2]]};
    if (welded[0] == welded[1] || welded[1] == welded[2] || welded[0] == welded[2]) continue;
    mesh.faces[kept++] = welded;
  }
  mesh.faces.resize(kept);
  return merged;
}

}  // namespace aimpath::surface
