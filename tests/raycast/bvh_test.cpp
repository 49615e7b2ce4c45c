// The BVH against the brute-force reference (random soups, heightfields, georeferenced
// coordinates), all_hits, the batch API, the hint, the tree's structure and bad input.
#include <algorithm>
#include <cstring>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "aimpath/core/error.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "bvh_isa.hpp"   // src/raycast: the instruction sets, forced in turn
#include "bvh_node.hpp"  // src/raycast: the tree, looked into
#include "test_meshes.hpp"

namespace aimpath::raycast {
namespace {

using testing::cube_mesh;
using testing::expect_same;
using testing::grid_mesh;
using testing::random_soup;

Vec3 unit_vector(std::mt19937& rng) {
  std::normal_distribution<double> g;
  for (;;) {
    const Vec3 v(g(rng), g(rng), g(rng));
    if (v.norm() > 1e-3) return v.normalized();
  }
}

// Half the rays are aimed at a random point of a random face (most hit, many through
// the thick of the mesh); half start anywhere around the box and go anywhere.
std::vector<Ray> random_rays(const TriangleMesh& mesh, int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Vec3 lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const Vec3& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3 size = hi - lo;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<std::size_t> face(0, mesh.faces.size() - 1);
  std::vector<Ray> rays;
  for (int k = 0; k < n; ++k) {
    Ray ray;
    ray.origin = lo - 0.25 * size +
                 1.5 * size.cwiseProduct(Vec3(unit(rng), unit(rng), unit(rng)));
    if (k % 2 == 0) {
      const Face& f = mesh.faces[face(rng)];
      double u = unit(rng), v = unit(rng);
      if (u + v > 1.0) {
        u = 1.0 - u;
        v = 1.0 - v;
      }
      const Vec3 target = (1.0 - u - v) * mesh.vertices[f[0]] + u * mesh.vertices[f[1]] +
                          v * mesh.vertices[f[2]];
      ray.direction = (target - ray.origin) * (0.5 + unit(rng));
    } else {
      ray.direction = unit_vector(rng) * (0.5 + unit(rng));
    }
    if (k % 7 == 3) ray.t_max = 0.5 + unit(rng);  // a range that cuts some hits off
    rays.push_back(ray);
  }
  return rays;
}

void check_against_brute_force(const TriangleMesh& mesh, const Bvh& bvh, int num_rays,
                               std::uint32_t seed) {
  int hits = 0;
  std::uint32_t hint = 0;
  for (const Ray& ray : random_rays(mesh, num_rays, seed)) {
    const std::optional<Hit> expected = first_hit_brute_force(mesh, ray);
    expect_same(bvh.first_hit(ray), expected, "no hint");
    expect_same(bvh.first_hit(ray, &hint), expected, "hint of the previous ray");
    if (::testing::Test::HasFailure()) return;
    hits += expected.has_value();
  }
  EXPECT_GT(hits, num_rays / 3);  // the comparison is not vacuous
}

TEST(Bvh, MatchesBruteForceOnRandomSoups) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const TriangleMesh mesh = random_soup(2000, 10.0, 0.8, seed);
    check_against_brute_force(mesh, Bvh(mesh), 10000, 100 + seed);
  }
}

TEST(Bvh, MatchesBruteForceOnRandomHeightfields) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> h(-0.3, 0.3);
    std::vector<double> heights(33 * 33);
    for (double& z : heights) z = h(rng);
    // 32 × 32 cells = 2048 triangles; a coarse integer grid on seed 1 puts many rays
    // exactly on edges and vertices, where ties occur.
    const double spacing = seed == 1 ? 1.0 : 0.3;
    const TriangleMesh mesh = grid_mesh(33, 33, spacing, [&](int i, int j) {
      return seed == 1 ? std::round(3.0 * heights[j * 33 + i]) : heights[j * 33 + i];
    });
    check_against_brute_force(mesh, Bvh(mesh), 12500, 200 + seed);
  }
}

TEST(Bvh, MatchesBruteForceFarFromTheOrigin) {
  // Georeferenced coordinates (UTM-like): the float boxes are coarser than the
  // triangles (float spacing 0.5 m at 6e6) and must still never cull a hit.
  const Vec3 offset(512345.25, 6012345.5, -48.0);
  TriangleMesh mesh = grid_mesh(20, 20, 0.05, [](int i, int j) {
    return 0.02 * std::sin(0.7 * i + 0.3 * j);
  });
  for (Vec3& p : mesh.vertices) p += offset;
  const Bvh bvh(mesh);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> xy(-0.1, 1.05), tilt(-0.3, 0.3);
  int hits = 0;
  for (int k = 0; k < 3000; ++k) {
    Ray ray;
    ray.origin = offset + Vec3(xy(rng), xy(rng), 0.3);
    ray.direction = Vec3(tilt(rng), tilt(rng), -1.0);
    const auto expected = first_hit_brute_force(mesh, ray);
    expect_same(bvh.first_hit(ray), expected, "ray " + std::to_string(k));
    hits += expected.has_value();
  }
  EXPECT_GT(hits, 1500);
}

TEST(Bvh, MatchesBruteForceForDirectionsOfEveryScale) {
  // The BVH scales the direction by a power of two without libm where it can (a normal
  // largest component below 2^1023) and falls back elsewhere (subnormal, huge): t, u, v
  // and the point must be the reference's bit for bit on both sides of each edge.
  const TriangleMesh mesh = grid_mesh(12, 12, 0.5, [](int i, int j) {
    return 0.3 * std::sin(0.9 * i + 0.4 * j);
  });
  const Bvh bvh(mesh);
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> xy(0.2, 5.3), tilt(-0.4, 0.4);
  int hits = 0;
  for (const int k : {-1074, -1070, -1050, -1023, -1022, -1021, -1000, -60, 0, 60, 1000,
                      1021, 1022, 1023}) {
    for (int n = 0; n < 40; ++n) {
      Ray ray;
      ray.origin = Vec3(xy(rng), xy(rng), 2.0);
      const Vec3 d(tilt(rng), tilt(rng), -1.0);
      ray.direction = Vec3(std::ldexp(d.x(), k), std::ldexp(d.y(), k), std::ldexp(d.z(), k));
      if (n % 4 == 1) ray.t_max = std::ldexp(2.5, -k);  // a finite range, scaled alike
      const auto expected = first_hit_brute_force(mesh, ray);
      const auto got = bvh.first_hit(ray);
      if (expected && !std::isfinite(expected->t)) {
        // Below 2^-1023 the distance itself overflows (t = inf, the point NaN, in the
        // reference too): the rest must still agree.
        ASSERT_TRUE(got);
        EXPECT_EQ(got->triangle, expected->triangle);
        EXPECT_EQ(got->t, expected->t);
        EXPECT_EQ(got->u, expected->u);
        EXPECT_EQ(got->v, expected->v);
      } else {
        expect_same(got, expected, "2^" + std::to_string(k));
      }
      if (HasFailure()) return;
      hits += expected.has_value();
    }
  }
  EXPECT_GT(hits, 14 * 40 / 2);
}

TEST(Bvh, MatchesBruteForceForEveryLeafSizeAndBinCount) {
  const TriangleMesh mesh = random_soup(600, 5.0, 0.6, 9);
  for (const BvhOptions& options :
       {BvhOptions{1, 2}, BvhOptions{2, 8}, BvhOptions{8, 16}, BvhOptions{255, 64}}) {
    SCOPED_TRACE("leaf " + std::to_string(options.max_leaf_size));
    check_against_brute_force(mesh, Bvh(mesh, options), 1500, 300);
  }
}

// The box test and leaf test exist as plain C++, SSE and AVX2 (chosen at run time): each
// forced in turn must give the brute force's hits bit for bit (the plain C++ path is the
// lane-by-lane reference of the SIMD ones), all_hits included.
TEST(Bvh, EveryInstructionSetGivesTheSameHits) {
  using detail::BvhIsa;
  EXPECT_EQ(detail::bvh_isa(), detail::best_bvh_isa());
  ASSERT_TRUE(detail::force_bvh_isa(BvhIsa::kScalar));  // always there
  const TriangleMesh soup = random_soup(1500, 8.0, 0.8, 41);
  const TriangleMesh field = grid_mesh(30, 30, 1.0, [](int i, int j) {
    return std::round(2.0 * std::sin(0.4 * i) * std::cos(0.3 * j));  // ties on edges
  });
  const Bvh soup_bvh(soup), field_bvh(field);
  int tested = 0;
  for (const BvhIsa isa : {BvhIsa::kScalar, BvhIsa::kSse, BvhIsa::kAvx2, BvhIsa::kAvx512}) {
    if (!detail::force_bvh_isa(isa)) continue;  // not on this CPU or build
    SCOPED_TRACE("isa " + std::to_string(static_cast<int>(isa)));
    ++tested;
    check_against_brute_force(soup, soup_bvh, 4000, 500);
    check_against_brute_force(field, field_bvh, 4000, 501);
    for (const Ray& ray : random_rays(soup, 300, 502)) {
      Ray line = ray;
      line.t_min = -std::numeric_limits<double>::infinity();  // the t_min < 0 path too
      for (const Ray& r : {ray, line}) {
        const auto hits = soup_bvh.all_hits(r);
        ASSERT_TRUE(detail::force_bvh_isa(BvhIsa::kScalar));
        const auto reference = soup_bvh.all_hits(r);
        ASSERT_TRUE(detail::force_bvh_isa(isa));
        ASSERT_EQ(hits.size(), reference.size());
        for (std::size_t k = 0; k < hits.size(); ++k) expect_same(hits[k], reference[k], "all_hits");
        expect_same(soup_bvh.first_hit(r), first_hit_brute_force(soup, r), "line");
      }
    }
    if (HasFailure()) break;
  }
  detail::force_bvh_isa(detail::best_bvh_isa());
  EXPECT_GE(tested, 1);
}

// Leaves of more than four triangles hold their corners in several groups of four (the
// AVX2 test's gather offsets), read by every instruction set's leaf test: each leaf size
// around the group boundaries, each instruction set, against the brute force.
TEST(Bvh, LeavesOfSeveralCornerGroupsUnderEveryInstructionSet) {
  using detail::BvhIsa;
  const TriangleMesh soup = random_soup(900, 6.0, 0.7, 77);
  const TriangleMesh field = grid_mesh(24, 24, 1.0, [](int i, int j) {
    return std::round(1.5 * std::sin(0.5 * i) * std::cos(0.4 * j));  // ties on edges
  });
  int tested = 0;
  for (const int leaf_size : {3, 4, 5, 8, 9, 13}) {
    const Bvh soup_bvh(soup, BvhOptions{leaf_size, 12});
    const Bvh field_bvh(field, BvhOptions{leaf_size, 12});
    if (leaf_size > 4) {  // not vacuous: some leaf has a second group
      int largest = 0;
      for (const BvhNode& node : BvhInternals::nodes(soup_bvh))
        for (int c = 0; c < kBvhWidth; ++c)
          if (node.child[c] != kEmptyChild) largest = std::max<int>(largest, node.count[c]);
      EXPECT_GT(largest, 4) << "leaf " << leaf_size;
    }
    for (const BvhIsa isa : {BvhIsa::kScalar, BvhIsa::kSse, BvhIsa::kAvx2, BvhIsa::kAvx512}) {
      if (!detail::force_bvh_isa(isa)) continue;
      SCOPED_TRACE("leaf " + std::to_string(leaf_size) + " isa " +
                   std::to_string(static_cast<int>(isa)));
      ++tested;
      check_against_brute_force(soup, soup_bvh, 600, 900 + leaf_size);
      check_against_brute_force(field, field_bvh, 600, 950 + leaf_size);
      if (HasFailure()) break;
    }
    if (HasFailure()) break;
  }
  detail::force_bvh_isa(detail::best_bvh_isa());
  EXPECT_GE(tested, 6);
}

// The AVX-512 path (chosen on CPUs that have it; its leaf test loads the corners one by
// one instead of gathering them) forced against the plain C++ one, bit for bit: camera
// rays from one point over a heightfield (the benchmark's setting), rays through every
// grid vertex and along grid edges (ties between adjacent triangles), the t_min < 0 line
// path, georeferenced coordinates, and leaves of up to 13 triangles (several corner
// groups, more distinct vertices than one group reaches).
TEST(Bvh, Avx512PathEqualsThePlainOneOnCameraAndGrazingRays) {
  using detail::BvhIsa;
  if (!detail::force_bvh_isa(BvhIsa::kAvx512)) GTEST_SKIP() << "no AVX-512 on this CPU or build";
  EXPECT_EQ(detail::best_bvh_isa(), BvhIsa::kAvx512);  // the widest is chosen
  for (const bool far_away : {false, true}) {
    const Vec3 offset = far_away ? Vec3(512345.25, 6012345.5, -48.0) : Vec3(0.0, 0.0, 0.0);
    TriangleMesh mesh = grid_mesh(40, 40, 0.25, [](int i, int j) {
      return 0.25 * std::round(4.0 * std::sin(0.3 * i) * std::cos(0.2 * j));  // ties on edges
    });
    for (Vec3& p : mesh.vertices) p += offset;
    std::vector<Ray> rays;
    std::mt19937 rng(far_away ? 61 : 60);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const Vec3 camera = offset + Vec3(5.0, 4.0, 6.0);
    for (int k = 0; k < 3000; ++k) {  // camera rays onto (and past) the field
      Ray ray;
      ray.origin = camera;
      ray.direction = offset + Vec3(11.0 * unit(rng) - 0.5, 11.0 * unit(rng) - 0.5, 0.0) - camera;
      rays.push_back(ray);
    }
    for (const Vec3& p : mesh.vertices) {  // through each vertex, and along an edge
      Ray through;
      through.origin = camera;
      through.direction = p - camera;
      rays.push_back(through);
      Ray along;
      along.origin = p + Vec3(-0.125, -0.125, 0.0);
      along.direction = Vec3(1.0, 1.0, 0.0);  // the cells' diagonal, in the surface
      rays.push_back(along);
      Ray down;
      down.origin = p + Vec3(0.0, 0.0, 1.0);
      down.direction = Vec3(0.0, 0.0, -1.0);  // vertical, through the vertex
      rays.push_back(down);
    }
    for (const int leaf_size : {4, 9, 13}) {
      const Bvh bvh(mesh, BvhOptions{leaf_size, 12});
      int hits = 0;
      for (std::size_t k = 0; k < rays.size(); ++k) {
        Ray line = rays[k];
        line.t_min = -std::numeric_limits<double>::infinity();
        for (const Ray& r : {rays[k], line}) {
          ASSERT_TRUE(detail::force_bvh_isa(BvhIsa::kAvx512));
          const auto got = bvh.first_hit(r);
          const auto all = bvh.all_hits(r);
          ASSERT_TRUE(detail::force_bvh_isa(BvhIsa::kScalar));
          const auto reference = bvh.first_hit(r);
          const auto all_reference = bvh.all_hits(r);
          const std::string where = "leaf " + std::to_string(leaf_size) + " ray " +
                                    std::to_string(k) + (far_away ? " far" : "");
          expect_same(got, reference, where);
          ASSERT_EQ(all.size(), all_reference.size()) << where;
          for (std::size_t i = 0; i < all.size(); ++i) expect_same(all[i], all_reference[i], where);
          hits += got.has_value();
        }
        if (HasFailure()) break;
      }
      EXPECT_GT(hits, static_cast<int>(rays.size()));  // over half of the 2 × rays hit
      if (HasFailure()) break;
    }
  }
  detail::force_bvh_isa(detail::best_bvh_isa());
}

TEST(Bvh, TreeIsDepthFirstAndBoxesNest) {
  const TriangleMesh mesh = random_soup(3000, 10.0, 0.5, 4);
  const BvhOptions options{4, 12};
  const Bvh bvh(mesh, options);
  const auto nodes = BvhInternals::nodes(bvh);
  ASSERT_EQ(nodes.size(), bvh.num_nodes());
  std::vector<int> face_seen(mesh.faces.size(), 0), node_seen(nodes.size(), 0);
  std::size_t in_leaves = 0;
  // Child box c of n contains box (lo, hi) (lanes of another node, or a vertex).
  auto contains = [](const BvhNode& n, int c, const double lo[3], const double hi[3]) {
    for (int a = 0; a < 3; ++a)
      if (lo[a] < n.bounds[a][c] || hi[a] > n.bounds[3 + a][c]) return false;
    return true;
  };
  // Every node once, children after their parent (depth-first), each child box around
  // its subtree: around its leaf's triangles, or around every box of its child node
  // (so, by induction, around every triangle below).
  std::vector<std::uint32_t> todo = {0};
  node_seen[0] = 1;
  for (std::size_t step = 0; !todo.empty() && step < nodes.size(); ++step) {
    const std::uint32_t i = todo.back();
    todo.pop_back();
    const BvhNode& n = nodes[i];
    int children = 0;
    for (int c = 0; c < kBvhWidth; ++c) {
      if (n.child[c] == kEmptyChild) {
        EXPECT_GT(n.bounds[0][c], n.bounds[3][c]) << "empty lane " << c << " of node " << i;
        continue;
      }
      ++children;
      if (n.count[c] > 0) {
        EXPECT_LE(n.count[c], 4u);
        const auto leaf = BvhInternals::leaf_faces(bvh, n, c);
        ASSERT_EQ(leaf.size(), n.count[c]);
        for (const std::uint32_t f : leaf) {
          ASSERT_LT(f, mesh.faces.size());
          ++face_seen[f];
          ++in_leaves;
          for (int k = 0; k < 3; ++k) {
            const Vec3& p = mesh.vertices[mesh.faces[f][k]];
            const double q[3] = {p.x(), p.y(), p.z()};
            EXPECT_TRUE(contains(n, c, q, q)) << "node " << i << " face " << f;
          }
        }
        continue;
      }
      ASSERT_EQ(n.child[c] % sizeof(BvhNode), 0u) << "node " << i << " child " << c;
      const std::size_t child = BvhInternals::inner_child(n, c);
      ASSERT_GT(child, i);
      ASSERT_LT(child, nodes.size());
      ASSERT_EQ(node_seen[child]++, 0) << "node " << child << " reached twice";
      const BvhNode& m = nodes[child];
      for (int d = 0; d < kBvhWidth; ++d) {
        if (m.child[d] == kEmptyChild) continue;
        const double lo[3] = {m.bounds[0][d], m.bounds[1][d], m.bounds[2][d]};
        const double hi[3] = {m.bounds[3][d], m.bounds[4][d], m.bounds[5][d]};
        EXPECT_TRUE(contains(n, c, lo, hi)) << "node " << i << " child " << c;
      }
      todo.push_back(static_cast<std::uint32_t>(child));
    }
    EXPECT_GE(children, i == 0 ? 1 : 2) << "node " << i;
  }
  EXPECT_TRUE(todo.empty());
  EXPECT_EQ(std::count(node_seen.begin(), node_seen.end(), 1),
            static_cast<std::ptrdiff_t>(nodes.size()));
  EXPECT_EQ(std::count(face_seen.begin(), face_seen.end(), 1), 3000);  // each face once
  EXPECT_EQ(in_leaves, 3000u);
  EXPECT_EQ(bvh.num_triangles(), 3000u);
  EXPECT_LE(bvh.depth(), 81);
  EXPECT_GT(bvh.memory_bytes(), 3000u * 24u);
}

// A tree refitted to moved vertices answers as the brute force over the moved mesh, hit for
// hit: a heightfield whose vertices in one patch move (as local smoothing moves them) and one
// where every vertex moves by up to a few cells (boxes far from the built ones), and a soup
// whose vertices all move; each under every instruction set. A refit to the vertices it was
// built from is the tree as built, byte for byte in its boxes.
TEST(Bvh, RefitAnswersAsTheBruteForceOverTheMovedMesh) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const TriangleMesh field = grid_mesh(48, 48, 0.1, [&](int i, int j) { return 0.05 * std::sin(0.3 * i + 0.2 * j); });
  TriangleMesh patch = field, everywhere = field;
  for (Vec3& p : patch.vertices) {
    if (p.x() > 1.0 && p.x() < 2.5 && p.y() > 0.8 && p.y() < 3.0) p.z() += 0.02 * g(rng);
  }
  for (Vec3& p : everywhere.vertices) p += Vec3(0.03 * g(rng), 0.03 * g(rng), 0.2 * g(rng));
  const TriangleMesh soup = random_soup(2000, 10.0, 0.8, 5);
  TriangleMesh soup_moved = soup;
  for (Vec3& p : soup_moved.vertices) p += 0.5 * Vec3(g(rng), g(rng), g(rng));
  for (const auto& [built, moved] : {std::pair{&field, &patch}, std::pair{&field, &everywhere},
                                     std::pair{&soup, &soup_moved}}) {
    Bvh bvh(*built);
    bvh.refit(*moved);
    for (const detail::BvhIsa isa : {detail::BvhIsa::kScalar, detail::BvhIsa::kSse, detail::BvhIsa::kAvx2,
                                     detail::BvhIsa::kAvx512}) {
      if (!detail::force_bvh_isa(isa)) continue;  // not on this CPU or build
      SCOPED_TRACE("isa " + std::to_string(static_cast<int>(isa)));
      check_against_brute_force(*moved, bvh, 2000, 300);
      if (HasFailure()) break;
    }
    detail::force_bvh_isa(detail::best_bvh_isa());
    if (HasFailure()) return;
  }
  Bvh built(soup), refitted(soup);
  refitted.refit(soup_moved);
  refitted.refit(soup);
  const auto a = BvhInternals::nodes(built), b = BvhInternals::nodes(refitted);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(std::memcmp(&a[i], &b[i], sizeof(BvhNode)), 0) << i;
  // bad input leaves the tree as it was
  TriangleMesh fewer = soup;
  fewer.faces.pop_back();
  EXPECT_THROW(refitted.refit(fewer), InputError);
  TriangleMesh nan = soup;
  nan.vertices[7].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(refitted.refit(nan), InputError);
  check_against_brute_force(soup, refitted, 2000, 301);
}

// The BVH's allocator leaves elements made without a value unwritten (the kernel has
// zeroed fresh pages already), so every byte the build keeps must be written by it: a
// build over heap blocks left dirty must equal, node for node and hit for hit, the first
// build. The mesh is small, so its arrays come from the recycled heap, not fresh pages.
TEST(Bvh, BuildDoesNotDependOnWhatItsMemoryHeld) {
  const TriangleMesh mesh = random_soup(500, 10.0, 0.5, 11);
  const Bvh first(mesh);
  {
    std::vector<std::vector<unsigned char>> junk;
    for (std::size_t bytes = 256; bytes <= (std::size_t{1} << 17); bytes += bytes / 2)
      junk.emplace_back(bytes, static_cast<unsigned char>(0xA5));
  }
  const Bvh second(mesh);
  ASSERT_EQ(first.num_nodes(), second.num_nodes());
  ASSERT_GT(first.num_nodes(), 1u);
  for (std::size_t i = 0; i < first.num_nodes(); ++i) {
    const BvhNode& a = BvhInternals::nodes(first)[i];
    const BvhNode& b = BvhInternals::nodes(second)[i];
    ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "node " << i;
    for (int c = 0; c < kBvhWidth; ++c) {
      if (a.count[c] == 0 || a.child[c] == kEmptyChild) continue;
      const auto fa = BvhInternals::leaf_faces(first, a, c);
      const auto fb = BvhInternals::leaf_faces(second, b, c);
      ASSERT_TRUE(std::equal(fa.begin(), fa.end(), fb.begin(), fb.end())) << "node " << i;
    }
  }
  int hits = 0;
  for (const Ray& ray : random_rays(mesh, 400, 12)) {
    const std::optional<Hit> expected = first.first_hit(ray);
    expect_same(second.first_hit(ray), expected, "second build");
    hits += expected.has_value();
  }
  EXPECT_GT(hits, 100);
}

TEST(Bvh, AllHitsThroughAClosedCubeAreTwoFacesSorted) {
  const TriangleMesh mesh = cube_mesh(-1.0, 1.0);
  const Bvh bvh(mesh);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> in(-0.9, 0.9);
  for (int k = 0; k < 500; ++k) {
    // A line through a random interior point, from outside the cube.
    const Vec3 inside(in(rng), in(rng), in(rng));
    const Vec3 d = unit_vector(rng);
    Ray ray;
    ray.origin = inside - 4.0 * d;
    ray.direction = d;
    const std::vector<Hit> hits = bvh.all_hits(ray);
    ASSERT_EQ(hits.size(), 2u) << "line " << k;
    EXPECT_LT(hits[0].t, hits[1].t);
    for (const Hit& h : hits)  // on the surface: one coordinate at ±1
      EXPECT_NEAR(h.point.cwiseAbs().maxCoeff(), 1.0, 1e-12);
    expect_same(bvh.first_hit(ray), hits[0], "first of all_hits");
    // The whole line (t from -inf) from the interior point: one hit behind, one ahead.
    ray.origin = inside;
    ray.t_min = -std::numeric_limits<double>::infinity();
    const std::vector<Hit> line = bvh.all_hits(ray);
    ASSERT_EQ(line.size(), 2u);
    EXPECT_LT(line[0].t, 0.0);
    EXPECT_GT(line[1].t, 0.0);
    ray.t_min = 0.0;  // t_max respected: only the first crossing
    ray.origin = inside - 4.0 * d;
    ray.t_max = 0.5 * (hits[0].t + hits[1].t);
    EXPECT_EQ(bvh.all_hits(ray).size(), 1u);
  }
}

TEST(Bvh, AllHitsEqualsEveryTriangleTestedAlone) {
  const TriangleMesh mesh = random_soup(300, 4.0, 1.0, 21);
  const Bvh bvh(mesh);
  std::vector<TriangleMesh> singles;
  for (const Face& f : mesh.faces) {
    TriangleMesh one;
    one.vertices = {mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]};
    one.faces = {{0, 1, 2}};
    singles.push_back(one);
  }
  std::size_t total = 0;
  for (const Ray& ray : random_rays(mesh, 200, 22)) {
    std::vector<std::uint32_t> expected;
    for (std::uint32_t f = 0; f < singles.size(); ++f)
      if (first_hit_brute_force(singles[f], ray)) expected.push_back(f);
    const std::vector<Hit> hits = bvh.all_hits(ray);
    std::vector<std::uint32_t> got;
    for (std::size_t k = 0; k < hits.size(); ++k) {
      got.push_back(hits[k].triangle);
      if (k > 0) {
        EXPECT_LE(hits[k - 1].t, hits[k].t);
      }
    }
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expected);
    total += hits.size();
  }
  EXPECT_GT(total, 200u);
}

TEST(Bvh, BatchEqualsSingleRays) {
  const TriangleMesh mesh = grid_mesh(40, 40, 0.25, [](int i, int j) {
    return 0.2 * std::sin(0.5 * i) + 0.1 * std::cos(0.7 * j);
  });
  const Bvh bvh(mesh);
  const std::vector<Ray> rays = random_rays(mesh, 5000, 31);
  for (const int threads : {1, 2, 3, 0}) {
    std::vector<std::optional<Hit>> hits(rays.size());
    bvh.first_hits(rays, hits, threads);
    for (std::size_t i = 0; i < rays.size(); ++i) {
      expect_same(hits[i], bvh.first_hit(rays[i]), "ray " + std::to_string(i));
      if (HasFailure()) return;
    }
  }
  std::vector<std::optional<Hit>> none;
  bvh.first_hits({}, none);  // empty batch
}

TEST(Bvh, HintNeverChangesTheHit) {
  const TriangleMesh mesh = grid_mesh(25, 25, 1.0, [](int i, int j) {
    return std::round(std::sin(0.5 * i) + std::cos(0.4 * j));
  });
  const Bvh bvh(mesh);
  std::mt19937 rng(8);
  std::uniform_int_distribution<std::uint32_t> any_face(0, mesh.faces.size() - 1);
  std::uniform_real_distribution<double> xy(-1.0, 25.0);
  const std::uint32_t kNoHint = std::numeric_limits<std::uint32_t>::max();
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    Ray ray;
    // Every fourth ray exactly through a vertex, where several triangles tie.
    ray.origin = k % 4 == 0 ? Vec3(std::round(xy(rng)), std::round(xy(rng)), 5.0)
                            : Vec3(xy(rng), xy(rng), 5.0);
    ray.direction = Vec3(0.05 * (k % 3), -0.03 * (k % 5), -1.0);
    const std::optional<Hit> none = bvh.first_hit(ray);
    const std::optional<Hit> reference = first_hit_brute_force(mesh, ray);
    expect_same(none, reference, "no hint");
    for (std::uint32_t hint :
         {reference ? reference->triangle : 0u, reference ? reference->triangle ^ 1u : 1u,
          any_face(rng), kNoHint, static_cast<std::uint32_t>(mesh.faces.size())}) {
      const std::uint32_t given = hint;
      expect_same(bvh.first_hit(ray, &hint), none, "hint " + std::to_string(given));
      EXPECT_EQ(hint, none ? none->triangle : given);  // updated on a hit only
      hint = given;
      expect_same(first_hit_brute_force(mesh, ray, &hint), none,
                  "brute force, hint " + std::to_string(given));
    }
    if (HasFailure()) return;
    hits += none.has_value();
  }
  EXPECT_GT(hits, 1500);
}

TEST(Bvh, RejectsBadInput) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}, {0, 3, 1}};
  EXPECT_THAT([&] { Bvh bvh(mesh); },
              ::testing::ThrowsMessage<InputError>(
                  ::testing::HasSubstr("face 1: vertex index 3 >= 3 vertices")));
  Ray ray;
  ray.origin = Vec3(0.1, 0.1, 1.0);
  EXPECT_THROW(first_hit_brute_force(mesh, ray), InputError);

  mesh.faces.pop_back();
  EXPECT_THROW(Bvh(mesh, BvhOptions{0, 12}), InputError);
  EXPECT_THROW(Bvh(mesh, BvhOptions{256, 12}), InputError);
  EXPECT_THROW(Bvh(mesh, BvhOptions{4, 1}), InputError);
  EXPECT_THROW(Bvh(mesh, BvhOptions{4, 65}), InputError);

  const Bvh bvh(mesh);
  std::vector<Ray> rays(3, ray);
  std::vector<std::optional<Hit>> hits(2);
  EXPECT_THAT([&] { bvh.first_hits(rays, hits); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("hits.size() 2")));
}

}  // namespace
}  // namespace aimpath::raycast

namespace aimpath::raycast {
namespace {

// visit_nearest prunes by the boxes' distance; every vertex lies in its leaf's box, so the
// nearest vertex found through it must equal the nearest vertex over all faces (brute
// force), for points inside, around and far from a random soup, with and without slack.
TEST(Bvh, VisitNearestFindsWhatABruteForceScanFinds) {
  const TriangleMesh mesh = testing::random_soup(3000, 10.0, 0.8, 7);
  const Bvh bvh(mesh);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coordinate(-8.0, 18.0);
  const auto vertex_distance = [&](std::uint32_t f, const Vec3& p) {
    double d = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) d = std::min(d, (mesh.vertices[mesh.faces[f][k]] - p).norm());
    return d;
  };
  for (int i = 0; i < 200; ++i) {
    const Vec3 p(coordinate(rng), coordinate(rng), coordinate(rng));
    double expected = std::numeric_limits<double>::infinity();
    for (std::uint32_t f = 0; f < mesh.num_faces(); ++f) expected = std::min(expected, vertex_distance(f, p));
    for (const double slack : {0.0, 0.5}) {
      double best = std::numeric_limits<double>::infinity();
      std::size_t visited = 0;
      bvh.visit_nearest(p, slack, best, [&](std::uint32_t f) {
        ++visited;
        best = std::min(best, vertex_distance(f, p));
        return best;
      });
      EXPECT_EQ(best, expected) << "point " << i << ", slack " << slack;
      EXPECT_LT(visited, mesh.num_faces()) << "point " << i << ": no pruning at all";
    }
  }
}

}  // namespace
}  // namespace aimpath::raycast
