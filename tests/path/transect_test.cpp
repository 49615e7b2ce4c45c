#include "aimpath/path/transect.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>

#include "aimpath/core/error.hpp"
#include "mesh_builders.hpp"

namespace aimpath::path {
namespace {

using testing::CylinderSpec;
using testing::GridSpec;

// Section points come from one interpolation along an edge of O(1) m: rounding only.
constexpr double kGeomTol = 1e-9;
// Two computations of the same crossing (ours and the reference's) agree to rounding.
constexpr double kSameTol = 1e-12;

double tilted(double x, double y) { return 1.0 + 0.2 * x - 0.1 * y; }
double sinusoid(double x, double y) { return 0.3 * std::sin(1.3 * x) * std::cos(0.9 * y); }

Vec3 on(double x, double y, double (*h)(double, double)) { return {x, y, h(x, y)}; }

// The mesh's own point above (x, y): off the grid vertices a sampled curved surface is
// below or above the analytic one by the interpolation error.
Vec3 on_mesh(const MeshSurface& s, double x, double y) {
  return {x, y, topmost_hit(s, x, y).value().point.z()};
}

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// Reference section by brute force over every edge (valid for a heightfield, where the
// vertical section is a single curve): vertices on the plane and strict edge crossings
// strictly between A and B along the chord, sorted along it.
std::vector<Vec3> brute_force_section(const MeshSurface& s, const Vec3& A, const Vec3& B) {
  const double cx = B.x() - A.x(), cy = B.y() - A.y(), L = std::hypot(cx, cy);
  auto p = [&](const Vec3& v) { return cy * (v.x() - A.x()) - cx * (v.y() - A.y()); };
  auto lambda = [&](const Vec3& v) { return (cx * (v.x() - A.x()) + cy * (v.y() - A.y())) / L; };
  std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (const Face& f : s.mesh.faces) {
    for (int e = 0; e < 3; ++e) {
      edges.insert(std::minmax(f[e], f[(e + 1) % 3]));
    }
  }
  std::vector<Vec3> out;
  for (std::uint32_t v = 0; v < s.mesh.num_vertices(); ++v) {
    if (p(s.mesh.vertices[v]) == 0.0) out.push_back(s.mesh.vertices[v]);
  }
  for (const auto& [a, b] : edges) {
    const Vec3& va = s.mesh.vertices[a];
    const Vec3& vb = s.mesh.vertices[b];
    const double pa = p(va), pb = p(vb);
    if ((pa < 0 && pb > 0) || (pa > 0 && pb < 0)) out.push_back(va + (pa / (pa - pb)) * (vb - va));
  }
  std::erase_if(out, [&](const Vec3& q) {
    const double l = lambda(q);
    return l <= 1e-9 || l >= L - 1e-9;
  });
  std::sort(out.begin(), out.end(), [&](const Vec3& a, const Vec3& b) { return lambda(a) < lambda(b); });
  return out;
}

// Properties every transect has, whatever the surface.
void expect_well_formed(const MeshSurface& s, const Trajectory& t, Orientation orientation) {
  ASSERT_GE(t.points.size(), 2u);
  EXPECT_EQ(t.mode, Mode::kTransect);
  EXPECT_EQ(t.points.front().p, t.targets.front());
  EXPECT_EQ(t.points.back().p, t.targets.back());
  std::size_t target = 0;
  double s_prev = 0.0;
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    const auto& pt = t.points[k];
    const int i = pt.segment;
    ASSERT_GE(i, 0);
    ASSERT_LT(i + 1, static_cast<int>(t.targets.size()));
    const Vec3& A = t.targets[i];
    const Vec3& B = t.targets[i + 1];
    const Vec3 r = (B - A).cross(Vec3::UnitZ()).normalized();
    EXPECT_LT(std::abs(r.dot(pt.p - A)), kGeomTol) << "point " << k << " off the cutting plane";
    if (target < t.targets.size() && pt.p == t.targets[target]) {
      EXPECT_EQ(pt.segment, std::min<int>(static_cast<int>(target), t.targets.size() - 2));
      ++target;
    }
    EXPECT_NEAR(pt.a.norm(), 1.0, 1e-12);
    EXPECT_NEAR(pt.n.norm(), 1.0, 1e-12);
    EXPECT_NEAR(pt.a.dot(pt.n), 0.0, 1e-12);
    EXPECT_LT((pt.o - pt.a.cross(pt.n)).norm(), 1e-12);
    if (pt.triangle && !pt.bridge) {
      ASSERT_LT(*pt.triangle, s.mesh.num_faces());
      const Vec3 expected_a = -outward_normal(s, *pt.triangle, pt.p, orientation);
      EXPECT_LT((pt.a - expected_a).norm(), 1e-12) << k;
    }
    if (k > 0) {
      EXPECT_GT((pt.p - t.points[k - 1].p).norm(), kGeomTol) << "duplicate at " << k;
      EXPECT_GE(pt.segment, t.points[k - 1].segment);
      EXPECT_NEAR(pt.s - s_prev, (pt.p - t.points[k - 1].p).norm(), 1e-12);
    }
    s_prev = pt.s;
  }
  EXPECT_EQ(target, t.targets.size()) << "targets missing or out of order";
}

// Each point other than a target lies on an edge of its triangle (or is a vertex).
void expect_on_edges(const MeshSurface& s, const Trajectory& t) {
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    const auto& pt = t.points[k];
    if (pt.bridge || std::find(t.targets.begin(), t.targets.end(), pt.p) != t.targets.end()) continue;
    // where a bridge leaves or lands: any surface point
    if ((k > 0 && t.points[k - 1].bridge) || (k + 1 < t.points.size() && t.points[k + 1].bridge)) continue;
    ASSERT_TRUE(pt.triangle);
    const Face& f = s.mesh.faces[*pt.triangle];
    double best = INFINITY;
    for (int e = 0; e < 3; ++e) {
      best = std::min(best, segment_distance(pt.p, s.mesh.vertices[f[e]], s.mesh.vertices[f[(e + 1) % 3]]));
    }
    EXPECT_LT(best, kSameTol) << "point " << k << " not on an edge of its triangle";
  }
}

// Along each segment the horizontal coordinate increases strictly (a heightfield section).
void expect_monotone(const Trajectory& t) {
  for (std::size_t k = 1; k < t.points.size(); ++k) {
    const int i = t.points[k - 1].segment;
    const Vec3 u = (t.targets[i + 1] - t.targets[i]).cwiseProduct(Vec3(1, 1, 0)).normalized();
    EXPECT_GT(u.dot(t.points[k].p - t.points[k - 1].p), 0.0) << "point " << k;
  }
}

void expect_matches_reference(const MeshSurface& s, const Trajectory& t) {
  for (std::size_t i = 0; i + 1 < t.targets.size(); ++i) {
    const std::vector<Vec3> ref = brute_force_section(s, t.targets[i], t.targets[i + 1]);
    std::vector<Vec3> ours;
    for (const auto& pt : t.points) {
      if (pt.segment == static_cast<int>(i) && pt.p != t.targets[i] && pt.p != t.targets[i + 1]) {
        ours.push_back(pt.p);
      }
    }
    ASSERT_EQ(ours.size(), ref.size()) << "segment " << i + 1;
    for (std::size_t k = 0; k < ref.size(); ++k) {
      EXPECT_LT((ours[k] - ref[k]).norm(), kSameTol) << "segment " << i + 1 << " point " << k;
    }
  }
}

template <typename E, typename F>
std::string expect_error(F&& f, std::initializer_list<const char*> needles) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    const std::string what = e.what();
    for (const char* n : needles) EXPECT_NE(what.find(n), std::string::npos) << what;
    return what;
  }
  return "";
}

TEST(Transect, TiltedPlaneRandomSegments) {
  const auto s = make_mesh_surface(testing::grid_mesh(GridSpec{-2, 2, -2, 2, 12, 12}, tilted));
  const Vec3 a_expected = -Vec3(-0.2, 0.1, 1.0).normalized();
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> u(-1.9, 1.9);
  for (int k = 0; k < 40; ++k) {
    const std::vector<Vec3> targets{on(u(rng), u(rng), tilted), on(u(rng), u(rng), tilted)};
    const Trajectory t = plan_transect(*s, targets);
    expect_well_formed(*s, t, Orientation::kFace);
    expect_on_edges(*s, t);
    expect_monotone(t);
    expect_matches_reference(*s, t);
    for (const auto& pt : t.points) {
      EXPECT_NEAR(pt.p.z(), tilted(pt.p.x(), pt.p.y()), kSameTol);
      EXPECT_LT((pt.a - a_expected).norm(), 1e-12);
      EXPECT_FALSE(pt.bridge);
    }
  }
}

TEST(Transect, SinusoidalSeabedSeveralTargets) {
  const auto s = make_mesh_surface(testing::grid_mesh(GridSpec{-3, 3, -3, 3, 30, 30}, sinusoid));
  const std::vector<Vec3> targets{on_mesh(*s, -2.5, -2.2), on_mesh(*s, 1.7, -0.3),
                                  on_mesh(*s, -0.4, 2.6), on_mesh(*s, 2.8, 2.9)};
  for (Orientation o : {Orientation::kFace, Orientation::kSmooth}) {
    TransectOptions options;
    options.orientation = o;
    const Trajectory t = plan_transect(*s, targets, options);
    expect_well_formed(*s, t, o);
    expect_on_edges(*s, t);
    expect_monotone(t);
    expect_matches_reference(*s, t);
    EXPECT_EQ(t.points.back().segment, 2);
    // shared targets appear once
    for (const Vec3& A : targets) {
      EXPECT_EQ(std::count_if(t.points.begin(), t.points.end(), [&](const auto& p) { return p.p == A; }), 1);
    }
  }
}

TEST(Transect, AlongAGridLine) {
  // spacing 0.25 is exact in binary: vertices lie exactly on y = 1
  const auto s = make_mesh_surface(testing::grid_mesh(GridSpec{0, 4, 0, 4, 16, 16}, sinusoid));
  for (double y : {1.0, 0.0, 4.0}) {  // inside, and along either border
    for (bool reverse : {false, true}) {
      std::vector<Vec3> targets{on_mesh(*s, 0.1, y), on_mesh(*s, 3.9, y)};
      if (reverse) std::swap(targets[0], targets[1]);
      SCOPED_TRACE("y = " + std::to_string(y) + (reverse ? " reversed" : ""));
      const Trajectory t = plan_transect(*s, targets);
      expect_well_formed(*s, t, Orientation::kFace);
      expect_on_edges(*s, t);
      expect_monotone(t);
      ASSERT_EQ(t.points.size(), 15u + 2u);  // the vertices x = 0.25 … 3.75, and A, B
      for (std::size_t k = 1; k + 1 < t.points.size(); ++k) {
        const double x = reverse ? 4.0 - 0.25 * k : 0.25 * k;
        EXPECT_EQ(t.points[k].p, on(x, y, sinusoid));  // the vertex itself, exactly
      }
    }
  }
}

TEST(Transect, AlongAndAcrossTheDiagonals) {
  const auto s = make_mesh_surface(testing::grid_mesh(GridSpec{0, 4, 0, 4, 16, 16}, sinusoid));
  // along the cells' diagonal edges, from vertex to vertex: exactly the diagonal vertices
  const std::vector<Vec3> along{on(0.5, 0.5, sinusoid), on(3.5, 3.5, sinusoid)};
  const Trajectory t = plan_transect(*s, along);
  expect_well_formed(*s, t, Orientation::kFace);
  expect_on_edges(*s, t);
  ASSERT_EQ(t.points.size(), 13u);
  for (std::size_t k = 1; k + 1 < t.points.size(); ++k) {
    EXPECT_EQ(t.points[k].p, on(0.5 + 0.25 * k, 0.5 + 0.25 * k, sinusoid));
  }
  // across them, through vertices and diagonal midpoints
  const std::vector<Vec3> across{on(0.5, 3.5, sinusoid), on(3.5, 0.5, sinusoid), on_mesh(*s, 3.5, 3.3)};
  const Trajectory x = plan_transect(*s, across);
  expect_well_formed(*s, x, Orientation::kFace);
  expect_on_edges(*s, x);
  expect_monotone(x);
  expect_matches_reference(*s, x);
}

TEST(Transect, TargetsGivenAsCameraHits) {
  const auto s = make_mesh_surface(testing::grid_mesh(GridSpec{-2, 2, -2, 2, 10, 10}, sinusoid));
  std::vector<raycast::Hit> hits;
  for (const Vec3& aim : {Vec3(-1.5, 0.3, 0), Vec3(1.2, -0.8, 0)}) {
    raycast::Ray ray;
    ray.origin = Vec3(0, 0, 3);
    ray.direction = aim - ray.origin;
    hits.push_back(*s->bvh.first_hit(ray));
  }
  const Trajectory t = plan_transect(*s, std::span<const raycast::Hit>(hits));
  expect_well_formed(*s, t, Orientation::kFace);
  expect_on_edges(*s, t);
  expect_monotone(t);
  expect_matches_reference(*s, t);
  EXPECT_EQ(t.points.front().triangle, hits[0].triangle);
}

// A pipe (closed cylinder along y) lying on the seabed plane z = 0, as a separate component.
struct PipeScene {
  CylinderSpec c;
  std::shared_ptr<const MeshSurface> s;
  explicit PipeScene(double x_offset) {
    c.x = x_offset;  // 0: the pipe's lowest vertices weld onto the seabed's grid line
    c.z = c.radius;
    s = make_mesh_surface(testing::concatenate(
        testing::grid_mesh(GridSpec{-3, 3, -2, 2, 24, 16}, [](double, double) { return 0.0; }),
        testing::cylinder_mesh(c)));
  }
  double top(double x) const {
    const double dx = x - c.x;
    return c.z + std::sqrt(std::max(0.0, c.radius * c.radius - dx * dx));
  }
};

// Never the underside, never inside: a point is on the seabed beside the pipe, or on the
// pipe's upper half.
void expect_on_top(const PipeScene& scene, const Trajectory& t) {
  const double sagitta = scene.c.radius * (1.0 - std::cos(std::numbers::pi / scene.c.around));
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    const Vec3& p = t.points[k].p;
    if (t.points[k].bridge) continue;
    const double dx = p.x() - scene.c.x, dz = p.z() - scene.c.z;
    if (std::abs(p.z()) < kGeomTol) {
      EXPECT_GE(std::abs(dx), scene.c.radius - kGeomTol) << "point " << k << " under the pipe";
    } else {
      EXPECT_GE(dz, -kGeomTol) << "point " << k << " on the underside";
      EXPECT_NEAR(std::hypot(dx, dz), scene.c.radius, sagitta + kGeomTol) << "point " << k;
      EXPECT_LE(p.z(), scene.top(p.x()) + kGeomTol);
    }
  }
}

void expect_straight_bridges(const Trajectory& t) {
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    if (!t.points[k].bridge) continue;
    EXPECT_FALSE(t.points[k].triangle);
    std::size_t lo = k, hi = k;
    while (t.points[lo].bridge) --lo;
    while (t.points[hi].bridge) ++hi;
    EXPECT_LT(segment_distance(t.points[k].p, t.points[lo].p, t.points[hi].p), kSameTol);
    EXPECT_GT((t.points[k].p - t.points[lo].p).norm(), kGeomTol);
    EXPECT_GT((t.points[k].p - t.points[hi].p).norm(), kGeomTol);
  }
}

TEST(Transect, AcrossAPipeFollowsItsTopOrStops) {
  for (double x_offset : {0.01, 0.0}) {
    SCOPED_TRACE("pipe at x = " + std::to_string(x_offset));
    const PipeScene scene(x_offset);
    const std::vector<Vec3> targets{{-2.0, 0.1, 0.0}, {2.0, 0.1, 0.0}};
    expect_error<ProcessingError>([&] { plan_transect(*scene.s, targets); },
                                  {"segment 1", "interrupted at", "along the chord"});
    TransectOptions options;
    options.bridge_gaps = true;
    const Trajectory t = plan_transect(*scene.s, targets, options);
    expect_well_formed(*scene.s, t, Orientation::kFace);
    expect_on_top(scene, t);
    expect_straight_bridges(t);
    const auto bridges = std::count_if(t.points.begin(), t.points.end(), [](const auto& p) { return p.bridge; });
    EXPECT_GE(bridges, 2);  // up onto the pipe and down beyond its silhouette
    // and it really went over the top
    const auto highest = std::max_element(t.points.begin(), t.points.end(),
                                          [](const auto& a, const auto& b) { return a.p.z() < b.p.z(); });
    EXPECT_GT(highest->p.z(), 2.0 * scene.c.radius - 0.01);
  }
}

TEST(Transect, OnThePipeTopStaysOnTop) {
  const PipeScene scene(0.01);
  const std::vector<Vec3> targets{{-0.35, 0.2, scene.top(-0.35)}, {0.4, -0.7, scene.top(0.4)}};
  // the targets are on facets, below the circle: take them from the mesh
  std::vector<raycast::Hit> hits;
  for (const Vec3& p : targets) hits.push_back(*topmost_hit(*scene.s, p.x(), p.y()));
  const Trajectory t = plan_transect(*scene.s, std::span<const raycast::Hit>(hits));
  expect_well_formed(*scene.s, t, Orientation::kFace);
  expect_on_edges(*scene.s, t);
  expect_monotone(t);
  expect_on_top(scene, t);
  for (const auto& pt : t.points) EXPECT_GT(pt.p.z(), scene.c.z);
}

TEST(Transect, OffThePipeBeyondItsSilhouette) {
  const PipeScene scene(0.01);
  std::vector<raycast::Hit> hits{*topmost_hit(*scene.s, 0.0, 0.3), *topmost_hit(*scene.s, 2.0, 0.3)};
  expect_error<ProcessingError>([&] { plan_transect(*scene.s, std::span<const raycast::Hit>(hits)); },
                                {"segment 1", "folds under"});
  TransectOptions options;
  options.bridge_gaps = true;
  const Trajectory t = plan_transect(*scene.s, std::span<const raycast::Hit>(hits), options);
  expect_well_formed(*scene.s, t, Orientation::kFace);
  expect_on_top(scene, t);
  expect_straight_bridges(t);
}

TEST(Transect, HoleStopsOrIsBridged) {
  GridSpec g{0, 4, 0, 2, 16, 8};
  g.skip_cell = [](int i, int j) { return i >= 6 && i <= 8 && j >= 2 && j <= 5; };  // x in [1.5, 2.25]
  const auto s = make_mesh_surface(testing::grid_mesh(g, tilted));
  const std::vector<Vec3> targets{on(0.3, 1.3, tilted), on(1.0, 1.1, tilted), on(3.7, 0.9, tilted)};
  expect_error<ProcessingError>([&] { plan_transect(*s, targets); }, {"segment 2", "mesh ends"});
  TransectOptions options;
  options.bridge_gaps = true;
  options.bridge_sample_step = 0.1;
  const Trajectory t = plan_transect(*s, targets, options);
  expect_well_formed(*s, t, Orientation::kFace);
  expect_on_edges(*s, t);
  expect_monotone(t);
  expect_straight_bridges(t);
  std::size_t bridges = 0;
  for (const auto& pt : t.points) {
    if (pt.bridge) {
      ++bridges;
      EXPECT_EQ(pt.segment, 1);
      EXPECT_GT(pt.p.x(), 1.5);
      EXPECT_LT(pt.p.x(), 2.25);
    } else {
      EXPECT_NEAR(pt.p.z(), tilted(pt.p.x(), pt.p.y()), kSameTol);
      EXPECT_FALSE(pt.p.x() > 1.5 + kGeomTol && pt.p.x() < 2.25 - kGeomTol && pt.p.y() > 0.5 &&
                   pt.p.y() < 1.5)
          << "a surface point inside the hole";
    }
  }
  // the gap is 0.75 m wide (plus the sampling step at most), probed every 0.1 m
  EXPECT_GE(bridges, 6u);
  EXPECT_LE(bridges, 10u);
}

TEST(Transect, RejectsBadInput) {
  const auto s = make_mesh_surface(testing::grid_mesh(GridSpec{-2, 2, -2, 2, 8, 8}, tilted));
  const std::vector<Vec3> one{on(0, 0, tilted)};
  EXPECT_THROW(plan_transect(*s, one), InputError);
  expect_error<ProcessingError>(
      [&] { plan_transect(*s, std::vector<Vec3>{on(0, 0, tilted), on(1, 1, tilted), on(1, 1, tilted)}); },
      {"segment 2", "vertically aligned"});
  expect_error<ProcessingError>(
      [&] { plan_transect(*s, std::vector<Vec3>{on(0, 0, tilted), on(5, 0, tilted)}); },
      {"target 2", "not on the mesh"});
  expect_error<ProcessingError>(
      [&] { plan_transect(*s, std::vector<Vec3>{on(0, 0, tilted), Vec3(1, 0, 3)}); },
      {"target 2", "not on the mesh"});
  expect_error<InputError>(
      [&] { plan_transect(*s, std::vector<Vec3>{Vec3(NAN, 0, 0), on(1, 0, tilted)}); }, {"target 1"});
  std::vector<raycast::Hit> hits(2);
  hits[1].triangle = static_cast<std::uint32_t>(s->mesh.num_faces());
  expect_error<InputError>([&] { plan_transect(*s, std::span<const raycast::Hit>(hits)); },
                           {"target 2", "out of range"});
  TransectOptions bad;
  bad.bridge_sample_step = -1.0;
  EXPECT_THROW(plan_transect(*s, std::vector<Vec3>{on(0, 0, tilted), on(1, 0, tilted)}, bad), InputError);
}

TEST(Transect, StandoffMovesEveryPointAlongMinusA) {
  const auto s = make_mesh_surface(testing::grid_mesh(GridSpec{-3, 3, -3, 3, 20, 20}, sinusoid));
  Trajectory t = plan_transect(*s, std::vector<Vec3>{on_mesh(*s, -2, -1), on_mesh(*s, 2, 1.5)});
  const Trajectory before = t;
  apply_standoff(t, 0.15);
  ASSERT_EQ(t.points.size(), before.points.size());
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    EXPECT_LT((t.points[k].p - before.points[k].p + 0.15 * before.points[k].a).norm(), 1e-15);
  }
}

}  // namespace
}  // namespace aimpath::path
