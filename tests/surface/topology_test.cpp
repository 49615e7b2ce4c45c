#include "aimpath/surface/topology.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "aimpath/core/error.hpp"

namespace aimpath::surface {
namespace {

// An n×n-vertex planar grid, two triangles per cell (CCW seen from +z); cells listed in
// skip are left out (a hole).
TriangleMesh grid_mesh(int n, const std::set<std::pair<int, int>>& skip = {}) {
  TriangleMesh mesh;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) mesh.vertices.emplace_back(i, j, 0.0);
  }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * n + i); };
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      if (skip.count({i, j})) continue;
      mesh.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return mesh;
}

// Reference adjacency by comparing every pair of faces (O(n²)).
MeshTopology brute_force_topology(const TriangleMesh& mesh) {
  MeshTopology t;
  t.neighbour.assign(mesh.faces.size(), {kNoFace, kNoFace, kNoFace});
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = mesh.faces[f][e], b = mesh.faces[f][(e + 1) % 3];
      std::vector<std::int32_t> others;
      for (std::size_t g = 0; g < mesh.faces.size(); ++g) {
        if (g == f) continue;
        const Face& h = mesh.faces[g];
        const bool has_a = std::find(h.begin(), h.end(), a) != h.end();
        const bool has_b = std::find(h.begin(), h.end(), b) != h.end();
        if (has_a && has_b) others.push_back(static_cast<std::int32_t>(g));
      }
      if (others.size() == 1) t.neighbour[f][e] = others[0];
    }
  }
  return t;
}

TriangleMesh tetrahedron() {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  mesh.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return mesh;
}

// A unit cube as MeshLab writes it: 6 quads with 4 vertices each (24 vertices, none
// shared), 12 triangles.
TriangleMesh unshared_cube() {
  const Vec3 corner[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const int quads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  TriangleMesh mesh;
  for (const auto& q : quads) {
    const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
    for (int k = 0; k < 4; ++k) mesh.vertices.push_back(corner[q[k]]);
    mesh.faces.push_back({base, base + 1, base + 2});
    mesh.faces.push_back({base, base + 2, base + 3});
  }
  return mesh;
}

TEST(Topology, GridNeighboursMatchBruteForce) {
  const TriangleMesh mesh = grid_mesh(6, {{2, 2}, {3, 1}});
  const MeshTopology topology = build_topology(mesh);
  EXPECT_EQ(topology.neighbour, brute_force_topology(mesh).neighbour);
}

TEST(Topology, GridCellHasExpectedNeighbours) {
  // 3×3 vertices: cell (0,0) holds faces 0 {0,1,4} and 1 {0,4,3}; cell (1,0) faces 2, 3;
  // cell (0,1) faces 4 {3,4,7}, 5.
  const TriangleMesh mesh = grid_mesh(3);
  const MeshTopology t = build_topology(mesh);
  ASSERT_EQ(t.neighbour.size(), 8u);
  EXPECT_EQ(t.neighbour[0][0], kNoFace);  // 0-1: bottom border
  EXPECT_EQ(t.neighbour[0][1], 3);        // 1-4: shared with the right cell's upper face {1,5,4}
  EXPECT_EQ(t.neighbour[0][2], 1);        // 4-0: the cell's diagonal
  EXPECT_EQ(t.neighbour[1][0], 0);
  EXPECT_EQ(t.neighbour[1][1], 4);        // 4-3: shared with the cell above
  EXPECT_EQ(t.neighbour[1][2], kNoFace);  // 3-0: left border
}

TEST(Topology, NeighbourRelationIsSymmetric) {
  const TriangleMesh mesh = grid_mesh(10, {{4, 4}, {5, 4}});
  const MeshTopology t = build_topology(mesh);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int e = 0; e < 3; ++e) {
      const std::int32_t g = t.neighbour[f][e];
      if (g == kNoFace) continue;
      const auto& back = t.neighbour[static_cast<std::size_t>(g)];
      EXPECT_EQ(std::count(back.begin(), back.end(), static_cast<std::int32_t>(f)), 1);
    }
  }
}

TEST(Topology, NonManifoldEdgeJoinsNoFace) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)};
  mesh.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};  // three sheets on edge 0-1
  const MeshTopology t = build_topology(mesh);
  for (const auto& n : t.neighbour) EXPECT_EQ(n, (std::array<std::int32_t, 3>{kNoFace, kNoFace, kNoFace}));
}

TEST(Topology, BoundaryLoopsOfDiscIsOne) {
  const TriangleMesh mesh = grid_mesh(8);
  EXPECT_EQ(count_boundary_loops(mesh, build_topology(mesh)), 1u);
}

TEST(Topology, BoundaryLoopsOfDiscWithHolesCountsEachHole) {
  const TriangleMesh mesh = grid_mesh(10, {{2, 2}, {2, 3}, {6, 6}});
  EXPECT_EQ(count_boundary_loops(mesh, build_topology(mesh)), 3u);
}

TEST(Topology, HolesTouchingAtACornerCountOnce) {
  // Cells (2,2) and (3,3) removed: the two holes share the vertex (3,3).
  const TriangleMesh mesh = grid_mesh(8, {{2, 2}, {3, 3}});
  EXPECT_EQ(count_boundary_loops(mesh, build_topology(mesh)), 2u);  // outer + one pinched hole
}

TEST(Topology, ClosedTetrahedronHasNoBoundary) {
  const TriangleMesh mesh = tetrahedron();
  const MeshTopology t = build_topology(mesh);
  for (const auto& n : t.neighbour) {
    for (std::int32_t g : n) EXPECT_NE(g, kNoFace);
  }
  EXPECT_EQ(count_boundary_loops(mesh, t), 0u);
}

TEST(Topology, OpenTetrahedronHasOneLoop) {
  TriangleMesh mesh = tetrahedron();
  mesh.faces.pop_back();
  EXPECT_EQ(count_boundary_loops(mesh, build_topology(mesh)), 1u);
}

TEST(Topology, EmptyMesh) {
  const TriangleMesh mesh;
  const MeshTopology t = build_topology(mesh);
  EXPECT_TRUE(t.neighbour.empty());
  EXPECT_EQ(count_boundary_loops(mesh, t), 0u);
}

TEST(Topology, MismatchedTopologyIsInputError) {
  const TriangleMesh mesh = grid_mesh(3);
  EXPECT_THROW(count_boundary_loops(mesh, MeshTopology{}), InputError);
}

TEST(Topology, EdgeLoopsCountsSeparateCycles) {
  // Two triangles' outlines and a square: three loops.
  std::vector<std::array<std::uint32_t, 2>> edges = {{0, 1}, {1, 2}, {2, 0}, {3, 4}, {5, 3}, {4, 5},
                                                     {10, 11}, {11, 12}, {12, 13}, {13, 10}};
  EXPECT_EQ(count_edge_loops(edges), 3u);
  std::reverse(edges.begin(), edges.end());  // order does not matter
  EXPECT_EQ(count_edge_loops(edges), 3u);
  EXPECT_EQ(count_edge_loops({}), 0u);
}

// Against a brute-force count (repeated relabelling to the smallest id in reach) on random
// graphs whose vertex ids are spread over the whole 32-bit range, with repeats and
// self-loops: the compact-id table must neither merge nor split vertices.
TEST(Topology, EdgeLoopsMatchBruteForceComponents) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int n_vertices = 1 + trial * 37;
    std::vector<std::uint32_t> id(n_vertices);
    for (auto& v : id) v = static_cast<std::uint32_t>(rng());
    std::sort(id.begin(), id.end());
    id.erase(std::unique(id.begin(), id.end()), id.end());
    std::uniform_int_distribution<std::size_t> pick(0, id.size() - 1);
    std::vector<std::array<std::uint32_t, 2>> edges(static_cast<std::size_t>(trial) * 29 + 1);
    for (auto& e : edges) e = {id[pick(rng)], id[pick(rng)]};

    std::vector<std::size_t> label(id.size());
    std::vector<bool> seen(id.size(), false);
    auto slot = [&](std::uint32_t v) { return static_cast<std::size_t>(std::lower_bound(id.begin(), id.end(), v) - id.begin()); };
    for (std::size_t i = 0; i < id.size(); ++i) label[i] = i;
    for (const auto& [a, b] : edges) seen[slot(a)] = seen[slot(b)] = true;
    for (std::size_t pass = 0; pass <= id.size(); ++pass) {  // a label moves at least one step per pass
      bool changed = false;
      for (const auto& [a, b] : edges) {
        const std::size_t m = std::min(label[slot(a)], label[slot(b)]);
        for (std::size_t s : {slot(a), slot(b)}) {
          changed |= label[s] != m;
          label[s] = m;
        }
      }
      if (!changed) break;
    }
    std::set<std::size_t> components;
    for (std::size_t i = 0; i < id.size(); ++i) {
      if (seen[i]) components.insert(label[i]);
    }
    EXPECT_EQ(count_edge_loops(edges), components.size()) << "trial " << trial;
  }
}

TEST(Topology, WeldCubeTo8Vertices) {
  TriangleMesh mesh = unshared_cube();
  ASSERT_EQ(mesh.vertices.size(), 24u);
  // Unwelded, every face is alone on its quad: 6 border loops.
  EXPECT_EQ(count_boundary_loops(mesh, build_topology(mesh)), 6u);
  EXPECT_EQ(weld_vertices(mesh), 16u);
  EXPECT_EQ(mesh.vertices.size(), 8u);
  EXPECT_EQ(mesh.faces.size(), 12u);
  EXPECT_EQ(count_boundary_loops(mesh, build_topology(mesh)), 0u);
  std::set<std::array<double, 3>> corners;
  for (const Vec3& v : mesh.vertices) corners.insert({v.x(), v.y(), v.z()});
  EXPECT_EQ(corners.size(), 8u);
}

TEST(Topology, WeldMergesClustersWithinTolerance) {
  // Clusters of up to 4 copies moved by < 0.1·tol, cluster centres ≥ 100·tol apart:
  // the expected result is one vertex per cluster whatever the order.
  constexpr double kTol = 1e-4;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.05 * kTol, 0.05 * kTol);
  std::uniform_int_distribution<int> copies(1, 4);
  TriangleMesh mesh;
  std::vector<std::uint32_t> cluster_of;
  std::size_t clusters = 0;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j, ++clusters) {
      const Vec3 centre(i * 100 * kTol, j * 100 * kTol, 0.3);
      for (int c = copies(rng); c > 0; --c) {
        mesh.vertices.push_back(centre + Vec3(jitter(rng), jitter(rng), jitter(rng)));
        cluster_of.push_back(static_cast<std::uint32_t>(clusters));
      }
    }
  }
  std::shuffle(mesh.vertices.begin(), mesh.vertices.end(), rng);  // order must not matter
  const std::size_t n = mesh.vertices.size();
  EXPECT_EQ(weld_vertices(mesh, kTol), n - clusters);
  EXPECT_EQ(mesh.vertices.size(), clusters);
}

TEST(Topology, WeldKeepsVerticesFartherThanTolerance) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(2e-3, 0, 0), Vec3(0, 2e-3, 0)};
  mesh.faces = {{0, 1, 2}};
  EXPECT_EQ(weld_vertices(mesh, 1e-3), 0u);
  EXPECT_EQ(mesh.vertices.size(), 3u);
  EXPECT_EQ(mesh.faces.size(), 1u);
}

TEST(Topology, WeldRemovesFacesThatCollapse) {
  TriangleMesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1 + 1e-12, 0, 0), Vec3(1, 1, 0)};
  mesh.faces = {{0, 1, 2}, {1, 3, 4}, {3, 4, 2}};
  mesh.vertex_normals.assign(5, Vec3::UnitZ());
  EXPECT_EQ(weld_vertices(mesh), 1u);
  EXPECT_EQ(mesh.faces.size(), 2u);  // {1,3,4} became {1,1,4}
  EXPECT_EQ(mesh.vertex_normals.size(), 4u);
  EXPECT_EQ(mesh.faces[1], (Face{1, 3, 2}));
}

TEST(Topology, WeldBadInputIsInputError) {
  TriangleMesh mesh = tetrahedron();
  EXPECT_THROW(weld_vertices(mesh, 0.0), InputError);
  EXPECT_THROW(weld_vertices(mesh, -1.0), InputError);
  EXPECT_THROW(weld_vertices(mesh, std::nan("")), InputError);
  mesh.faces.push_back({0, 1, 9});
  EXPECT_THROW(weld_vertices(mesh), InputError);
  EXPECT_EQ(mesh.vertices.size(), 4u);  // untouched on error
}

TEST(Topology, WeldLeavesNonFiniteVerticesAlone) {
  TriangleMesh mesh;
  const double nan = std::nan("");
  mesh.vertices = {Vec3(nan, 0, 0), Vec3(nan, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 0)};
  EXPECT_EQ(weld_vertices(mesh, 1e-9), 1u);  // only the finite pair merges
  EXPECT_EQ(mesh.vertices.size(), 3u);
}

// Pairs straddling the weld's cell walls (coordinates at multiples of 2 × tol, the cell
// edge, ± a fraction of tol) in every direction, against the brute-force rule: a vertex
// joins the cluster of the first earlier vertex within tol, and clusters here are
// unambiguous (their members within 0.45 tol of the centre, centres 10 tol apart).
TEST(Topology, WeldAcrossCellWallsMatchesBruteForce) {
  constexpr double kTol = 1e-3;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> offset(-0.2 * kTol, 0.2 * kTol);
  std::uniform_int_distribution<int> cell(-20, 20);
  TriangleMesh mesh;
  for (int c = 0; c < 400; ++c) {
    // a cell corner far from the other clusters (corners 10 cells = 20 tol apart)
    const Vec3 centre(10 * cell(rng) * 2 * kTol, 10 * cell(rng) * 2 * kTol, 10 * cell(rng) * 2 * kTol);
    for (int k = 0; k < 3; ++k) mesh.vertices.push_back(centre + Vec3(offset(rng), offset(rng), offset(rng)));
  }
  std::shuffle(mesh.vertices.begin(), mesh.vertices.end(), rng);
  const std::vector<Vec3> input = mesh.vertices;
  std::vector<Vec3> reps;  // brute force
  for (const Vec3& p : input) {
    if (std::none_of(reps.begin(), reps.end(), [&](const Vec3& r) { return (r - p).norm() <= kTol; }))
      reps.push_back(p);
  }
  for (std::uint32_t i = 0; i + 2 < input.size(); i += 3) mesh.faces.push_back({i, i + 1, i + 2});
  weld_vertices(mesh, kTol);
  EXPECT_EQ(mesh.vertices, reps);  // the same representatives, in the same order
}

}  // namespace
}  // namespace aimpath::surface
