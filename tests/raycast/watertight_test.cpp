// The ray–triangle test on its own: closed form (paper Eq. 9), t range, edges and
// vertices, tiny triangles, bad rays, degenerate faces. Every case runs through both
// the BVH and the brute-force reference.
#include <cmath>
#include <tuple>
#include <bit>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "aimpath/raycast/bvh.hpp"
#include "test_meshes.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {
namespace {

using testing::grid_mesh;

// Paper Eq. 9 (Möller–Trumbore) in double: t, u, v of the ray against V0, V1, V2.
Vec3 closed_form(const Vec3& p, const Vec3& d, const Vec3& v0, const Vec3& v1,
                 const Vec3& v2) {
  const Vec3 e1 = v1 - v0, e2 = v2 - v0, s = p - v0;
  const double den = d.cross(e2).dot(e1);
  return Vec3(s.cross(e1).dot(e2), d.cross(e2).dot(s), s.cross(e1).dot(d)) / den;
}

TriangleMesh one_triangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  TriangleMesh mesh;
  mesh.vertices = {a, b, c};
  mesh.faces = {{0, 1, 2}};
  return mesh;
}

// Both paths must agree exactly: they run the same double arithmetic.
std::optional<Hit> hit_both(const TriangleMesh& mesh, const Bvh& bvh, const Ray& ray) {
  const std::optional<Hit> a = bvh.first_hit(ray);
  const std::optional<Hit> b = first_hit_brute_force(mesh, ray);
  EXPECT_EQ(a.has_value(), b.has_value());
  if (a && b) {
    EXPECT_EQ(a->triangle, b->triangle);
    EXPECT_EQ(a->t, b->t);
    EXPECT_EQ(a->u, b->u);
    EXPECT_EQ(a->v, b->v);
  }
  return a;
}

TEST(Watertight, MatchesClosedFormOfEq9) {
  // Two solutions of the same 3×3 system (Eq. 8): agreement to a few ulps of the
  // scene's scale (10 m), far below the millimetre the targets need.
  constexpr double kTol = 1e-12;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-5.0, 5.0);
  std::uniform_real_distribution<double> bary(0.02, 0.96);
  int hits = 0;
  for (int k = 0; k < 500; ++k) {
    const Vec3 v0(pos(rng), pos(rng), pos(rng)), v1(pos(rng), pos(rng), pos(rng)),
        v2(pos(rng), pos(rng), pos(rng));
    const TriangleMesh mesh = one_triangle(v0, v1, v2);
    const Bvh bvh(mesh);
    double u = bary(rng), v = bary(rng);
    if (u + v > 0.98) {
      u *= 0.5;
      v *= 0.5;
    }
    const Vec3 target = (1.0 - u - v) * v0 + u * v1 + v * v2;
    // The origin 1–3 m off the triangle's plane, up to 2 m aside: never grazing, so the
    // system is well conditioned.
    const Vec3 normal = (v1 - v0).cross(v2 - v0).normalized();
    Ray ray;
    Vec3 aside = 0.4 * Vec3(pos(rng), pos(rng), pos(rng));
    aside -= aside.dot(normal) * normal;
    ray.origin = target + (2.0 + 0.2 * pos(rng)) * normal * (k % 2 ? 1.0 : -1.0) + aside;
    ray.direction = (target - ray.origin) * 0.37;  // not unit: t in units of |d|
    const Vec3 tuv = closed_form(ray.origin, ray.direction, v0, v1, v2);
    const std::optional<Hit> hit = hit_both(mesh, bvh, ray);
    ASSERT_TRUE(hit) << "case " << k;
    ++hits;
    EXPECT_NEAR(hit->t, tuv[0], kTol * std::abs(tuv[0]));
    EXPECT_NEAR(hit->u, tuv[1], kTol);
    EXPECT_NEAR(hit->v, tuv[2], kTol);
    EXPECT_NEAR(hit->t, 1.0 / 0.37, kTol * 10.0);
    EXPECT_EQ(hit->triangle, 0u);
    EXPECT_NEAR((hit->point - target).norm(), 0.0, kTol * 20.0);
    EXPECT_NEAR(hit->w(), 1.0 - u - v, kTol);
  }
  EXPECT_EQ(hits, 500);
}

TEST(Watertight, OutsideTheTriangleMisses) {
  const TriangleMesh mesh = one_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const Bvh bvh(mesh);
  for (const Vec3& o : {Vec3(0.6, 0.6, 1), Vec3(-0.01, 0.5, 1), Vec3(0.5, -0.01, 1),
                        Vec3(1.01, 0, 1)}) {
    Ray ray;
    ray.origin = o;
    EXPECT_FALSE(hit_both(mesh, bvh, ray)) << o.transpose();
  }
}

TEST(Watertight, RespectsTminAndTmax) {
  const TriangleMesh mesh = one_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const Bvh bvh(mesh);
  Ray ray;
  ray.origin = Vec3(0.25, 0.25, 2.0);
  ray.direction = Vec3(0, 0, -0.5);  // hit at t = 4
  ASSERT_TRUE(hit_both(mesh, bvh, ray));
  EXPECT_EQ(hit_both(mesh, bvh, ray)->t, 4.0);

  ray.t_max = 4.0;  // the range is closed
  EXPECT_TRUE(hit_both(mesh, bvh, ray));
  ray.t_max = std::nextafter(4.0, 0.0);
  EXPECT_FALSE(hit_both(mesh, bvh, ray));

  ray.t_max = std::numeric_limits<double>::infinity();
  ray.t_min = std::nextafter(4.0, 5.0);
  EXPECT_FALSE(hit_both(mesh, bvh, ray));

  // Behind the origin: the triangle lies at t = -4.
  ray.t_min = 0.0;
  ray.direction = Vec3(0, 0, 0.5);
  EXPECT_FALSE(hit_both(mesh, bvh, ray));
  ray.t_min = -10.0;
  ASSERT_TRUE(hit_both(mesh, bvh, ray));
  EXPECT_EQ(hit_both(mesh, bvh, ray)->t, -4.0);

  ray.t_min = 5.0;  // empty range
  ray.t_max = 3.0;
  EXPECT_FALSE(hit_both(mesh, bvh, ray));
}

TEST(Watertight, HitsBothFacesOfATriangle) {
  const TriangleMesh mesh = one_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const Bvh bvh(mesh);
  Ray down, up;
  down.origin = Vec3(0.2, 0.3, 1.0);
  up.origin = Vec3(0.2, 0.3, -1.0);
  up.direction = Vec3::UnitZ();
  const auto a = hit_both(mesh, bvh, down), b = hit_both(mesh, bvh, up);
  ASSERT_TRUE(a && b);
  EXPECT_DOUBLE_EQ(a->u, b->u);
  EXPECT_DOUBLE_EQ(a->v, b->v);
}

// Heights in {0, 1}: slopes of at most 45°, so a ray within 30° of vertical sees the
// triangles around an interior vertex cover a neighbourhood of it.
double bumpy(int i, int j) { return ((i * 7 + j * 3) % 5 == 0) ? 1.0 : 0.0; }

TEST(Watertight, VerticalRaysThroughGridVerticesAndEdgesNeverMiss) {
  const TriangleMesh mesh = grid_mesh(12, 12, 1.0, bumpy);
  const Bvh bvh(mesh);
  int tested = 0;
  for (int j = 1; j < 11; ++j) {
    for (int i = 1; i < 11; ++i) {
      // The vertex, the midpoints of the x and y edges and of the cell diagonal.
      for (const Vec3& xy : {Vec3(i, j, 0), Vec3(i + 0.5, j, 0), Vec3(i, j + 0.5, 0),
                             Vec3(i + 0.5, j + 0.5, 0)}) {
        if (xy.x() > 10.5 || xy.y() > 10.5) continue;
        Ray ray;
        ray.origin = Vec3(xy.x(), xy.y(), 5.0);
        const auto hit = hit_both(mesh, bvh, ray);
        ASSERT_TRUE(hit) << "vertical ray at " << xy.transpose();
        ++tested;
        EXPECT_EQ(hit->point.x(), xy.x());
        EXPECT_EQ(hit->point.y(), xy.y());
        if (xy.x() == i && xy.y() == j) {
          EXPECT_EQ(hit->point.z(), bumpy(i, j));
          // all_hits counts the surface once or more (every triangle of the fan at most
          // once), all at the same height.
          const std::vector<Hit> all = bvh.all_hits(ray);
          EXPECT_GE(all.size(), 1u);
          EXPECT_LE(all.size(), 6u);
          for (const Hit& h : all) EXPECT_EQ(h.point.z(), bumpy(i, j));
        }
        ray.direction = Vec3::UnitZ();  // from below
        ray.origin.z() = -5.0;
        ASSERT_TRUE(hit_both(mesh, bvh, ray)) << "upward ray at " << xy.transpose();
      }
    }
  }
  EXPECT_GT(tested, 300);
}

TEST(Watertight, TiltedRaysThroughGridVerticesNeverMiss) {
  const TriangleMesh mesh = grid_mesh(12, 12, 1.0, bumpy);
  const Bvh bvh(mesh);
  // Integer directions within 30° of vertical; the origin is an integer multiple back
  // along them, so the exact ray passes through the vertex.
  const Vec3 dirs[] = {{1, 0, -3}, {0, 1, -3}, {1, 1, -3}, {-1, 1, -4}, {1, -1, -5},
                       {-1, -1, -3}, {2, 1, -4}};
  for (int j = 1; j < 11; ++j) {
    for (int i = 1; i < 11; ++i) {
      const Vec3 vertex(i, j, bumpy(i, j));
      for (const Vec3& d : dirs) {
        Ray ray;
        ray.origin = vertex - 3.0 * d;
        ray.direction = d;
        const auto hit = hit_both(mesh, bvh, ray);
        ASSERT_TRUE(hit) << "vertex " << vertex.transpose() << " dir " << d.transpose();
        EXPECT_NEAR((hit->point - vertex).norm(), 0.0, 1e-12);
        // Through the midpoint of the diagonal edge too.
        const Vec3 mid = 0.5 * (vertex + Vec3(i - 1, j - 1, bumpy(i - 1, j - 1)));
        ray.origin = mid - 2.0 * d;
        ASSERT_TRUE(hit_both(mesh, bvh, ray)) << "edge midpoint " << mid.transpose();
      }
    }
  }
}

TEST(Watertight, RandomRaysThroughSharedEdgesOfAFineGridNeverMiss) {
  // Non-integer geometry: rays aimed at random points on interior edges. The exact ray
  // passes within rounding of the edge, and the two triangles beside it together
  // cover that neighbourhood.
  const TriangleMesh mesh = grid_mesh(30, 30, 0.1, [](int i, int j) {
    return 0.3 * std::sin(0.4 * i) * std::cos(0.3 * j);
  });
  const Bvh bvh(mesh);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> cell(1, 27);
  std::uniform_real_distribution<double> s(0.0, 1.0), tilt(-0.4, 0.4);
  for (int k = 0; k < 2000; ++k) {
    const int i = cell(rng), j = cell(rng);
    const Vec3& a = mesh.vertices[j * 30 + i];
    const Vec3& b = mesh.vertices[(k % 3 == 0 ? j + 1 : j) * 30 + (k % 3 == 1 ? i : i + 1)];
    const Vec3 on_edge = a + s(rng) * (b - a);
    Ray ray;
    ray.direction = Vec3(tilt(rng), tilt(rng), -1.0);
    ray.origin = on_edge - 2.5 * ray.direction;
    const auto hit = hit_both(mesh, bvh, ray);
    ASSERT_TRUE(hit) << "case " << k;
    EXPECT_NEAR((hit->point - on_edge).norm(), 0.0, 1e-9);
  }
}

TEST(Watertight, TinyTrianglesFarFromTheOriginAreHit) {
  // 1e-6 m edges, 1 km from the vehicle origin: no epsilon may drop them.
  const Vec3 base(1000.0, -700.0, -300.0);
  const double e = 1e-6;
  TriangleMesh mesh = one_triangle(base, base + Vec3(e, 0, 0), base + Vec3(0, e, 0));
  mesh.vertices.push_back(base + Vec3(e, e, 0));
  mesh.faces.push_back({1, 3, 2});
  const Bvh bvh(mesh);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> bary(0.05, 0.45);
  for (int k = 0; k < 200; ++k) {
    const double u = bary(rng), v = bary(rng);
    const Vec3 target = base + Vec3(u * e, v * e, 0);
    for (const Vec3& origin : {Vec3(0, 0, 0), Vec3(1000.2, -700.1, -298.0)}) {
      Ray ray;
      ray.origin = origin;
      ray.direction = target - origin;
      const auto hit = hit_both(mesh, bvh, ray);
      ASSERT_TRUE(hit) << "case " << k;
      EXPECT_EQ(hit->triangle, 0u);
      // Relative error of a few ulps of 1 km.
      EXPECT_NEAR((hit->point - target).norm(), 0.0, 1e-9);
      EXPECT_NEAR(hit->u, u, 1e-4);
    }
  }
}

TEST(Watertight, BadRaysNeverHit) {
  const TriangleMesh mesh = one_triangle({-1, -1, 0}, {1, -1, 0}, {0, 1, 0});
  const Bvh bvh(mesh);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Vec3 dirs[] = {{nan, 0, -1}, {0, 0, nan}, {0, 0, 0}, {0, 0, -inf}, {inf, 0, -1}};
  for (const Vec3& d : dirs) {
    Ray ray;
    ray.origin = Vec3(0, 0, 1);
    ray.direction = d;
    EXPECT_FALSE(hit_both(mesh, bvh, ray)) << d.transpose();
    EXPECT_TRUE(bvh.all_hits(ray).empty());
  }
  Ray ray;
  ray.origin = Vec3(nan, 0, 1);
  EXPECT_FALSE(hit_both(mesh, bvh, ray));
  ray.origin = Vec3(0, 0, inf);
  EXPECT_FALSE(hit_both(mesh, bvh, ray));
  ray.origin = Vec3(0, 0, 1);
  ray.t_min = nan;
  EXPECT_FALSE(hit_both(mesh, bvh, ray));
  ray.t_min = 0.0;
  ray.t_max = nan;
  EXPECT_FALSE(hit_both(mesh, bvh, ray));
}

TEST(Watertight, ExtremeDirectionScalesStillHit) {
  // t is in units of |direction|; huge or tiny directions are scaled internally.
  const TriangleMesh mesh = one_triangle({-1, -1, 0}, {1, -1, 0}, {0, 1, 0});
  const Bvh bvh(mesh);
  for (const double scale : {1e-300, 1e-30, 1e30, 1e300}) {
    Ray ray;
    ray.origin = Vec3(0.1, 0.0, 2.0);
    ray.direction = Vec3(0, 0, -scale);
    const auto hit = hit_both(mesh, bvh, ray);
    ASSERT_TRUE(hit) << scale;
    EXPECT_NEAR(hit->t * scale, 2.0, 1e-14);
    EXPECT_NEAR(hit->point.z(), 0.0, 1e-14);
  }
}

TEST(Watertight, DegenerateFacesAreSkippedAtBuild) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {nan, 0, 0}, {0.5, 0.5, 1}};
  mesh.faces = {{0, 1, 3},   // collinear: zero area
                {0, 0, 2},   // repeated vertex
                {0, 4, 2},   // NaN vertex
                {0, 1, 2},   // the good one, z = 0
                {1, 1, 1}};  // a point
  const Bvh bvh(mesh);
  EXPECT_EQ(bvh.num_triangles(), 1u);
  Ray ray;
  ray.origin = Vec3(0.2, 0.2, 3);
  auto hit = hit_both(mesh, bvh, ray);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->triangle, 3u);
  // Along the collinear face's line, in its (zero-area) plane: nothing to hit.
  ray.origin = Vec3(-1, 0, 0);
  ray.direction = Vec3(1, 0, 0);
  for (const Hit& h : bvh.all_hits(ray)) EXPECT_EQ(h.triangle, 3u);
  // A hint naming a degenerate face is ignored.
  std::uint32_t hint = 0;
  ray.origin = Vec3(0.2, 0.2, 3);
  ray.direction = -Vec3::UnitZ();
  hit = bvh.first_hit(ray, &hint);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hint, 3u);
  hint = 2;
  EXPECT_EQ(first_hit_brute_force(mesh, ray, &hint)->triangle, 3u);
}

TEST(Watertight, OnlyDegenerateFacesBuildAnEmptyTree) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  mesh.faces = {{0, 1, 2}};
  const Bvh bvh(mesh);
  EXPECT_EQ(bvh.num_triangles(), 0u);
  EXPECT_EQ(bvh.num_nodes(), 0u);
  Ray ray;
  ray.origin = Vec3(1, 0, 1);
  EXPECT_FALSE(hit_both(mesh, bvh, ray));
  const Bvh empty(TriangleMesh{});
  EXPECT_FALSE(empty.first_hit(ray));
  EXPECT_TRUE(empty.all_hits(ray).empty());
}

// Which rays prepare_ray rejects (its checks are SIMD compares of the six coordinates,
// the reference's one branch each): a NaN or infinity in any coordinate of the origin or
// the direction, an origin coordinate beyond kMaxCoordinate, on every axis, both signs.
TEST(Watertight, FastRayPreparationRejectsWhatTheReferenceRejects) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const double big = detail::kMaxCoordinate;
  const double beyond = std::nextafter(big, inf);
  const double dmax = std::numeric_limits<double>::max();
  int rejected = 0, accepted = 0;
  for (int a = 0; a < 3; ++a)
    for (const double x : {nan, inf, -inf, big, -big, beyond, -beyond, dmax, -dmax, 0.0})
      for (const bool in_origin : {true, false}) {
        Ray ray;
        ray.origin = Vec3(1.0, -2.0, 3.0);
        ray.direction = Vec3(0.25, -0.5, -1.0);
        (in_origin ? ray.origin : ray.direction)[a] = x;
        detail::PreparedRay fast, reference;
        const bool ok_fast = detail::prepare_ray(ray, &fast);
        ASSERT_EQ(ok_fast, detail::prepare_ray_reference(ray, &reference))
            << "axis " << a << (in_origin ? " origin " : " direction ") << x;
        (ok_fast ? accepted : rejected) += 1;
      }
  // NaN and ±inf everywhere, and ±beyond and ±dmax in the origin: 3 · (6 + 4) rejected
  EXPECT_EQ(rejected, 30);
  EXPECT_EQ(accepted, 30);
}

// The ray preparation without libm calls gives the reference's PreparedRay bit for bit,
// and make_hit the reference's ldexp, for directions of every scale (normal, subnormal,
// near overflow), every sign and dominant axis, and finite and infinite t ranges.
TEST(Watertight, FastRayPreparationEqualsTheReference) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> scale(-1074, 1023);
  auto same = [](double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); };
  int checked = 0;
  for (int k = 0; k < 20000; ++k) {
    Ray ray;
    ray.origin = Vec3(unit(rng), unit(rng), unit(rng)) * 10.0;
    const int e = k < 200 ? -1074 + k : k < 400 ? 1023 - (k - 200) : scale(rng);
    ray.direction = Vec3(unit(rng), unit(rng), unit(rng)) * std::ldexp(1.0, e);
    if (k % 7 == 0) ray.direction[k % 3] = 0.0;
    if (k % 5 == 0) ray.t_max = std::abs(unit(rng)) * 100.0;
    if (k % 11 == 0) ray.t_min = -std::abs(unit(rng));
    detail::PreparedRay fast, reference;
    const bool ok_fast = detail::prepare_ray(ray, &fast);
    const bool ok_reference = detail::prepare_ray_reference(ray, &reference);
    ASSERT_EQ(ok_fast, ok_reference) << k;
    if (!ok_fast) continue;
    ++checked;
    for (int a = 0; a < 3; ++a) {
      ASSERT_TRUE(same(fast.org[a], reference.org[a])) << k;
      ASSERT_TRUE(same(fast.dir[a], reference.dir[a])) << k << " axis " << a;
    }
    ASSERT_EQ(fast.t_exponent, reference.t_exponent) << k;
    ASSERT_TRUE(same(fast.t_min, reference.t_min)) << k;
    ASSERT_TRUE(same(fast.t_max, reference.t_max)) << k;
    ASSERT_EQ(std::tie(fast.kx, fast.ky, fast.kz), std::tie(reference.kx, reference.ky, reference.kz)) << k;
    ASSERT_TRUE(same(fast.sx, reference.sx) && same(fast.sy, reference.sy) && same(fast.sz, reference.sz)) << k;
    const detail::Candidate candidate{std::abs(unit(rng)) * std::ldexp(1.0, scale(rng) / 2), 0.25, 0.5};
    const Hit hit = detail::make_hit(ray, fast, candidate, 3);
    ASSERT_TRUE(same(hit.t, std::ldexp(candidate.t, -fast.t_exponent))) << k;
  }
  EXPECT_GT(checked, 18000);
}

}  // namespace
}  // namespace aimpath::raycast
