// The private 2D Delaunay triangulator of the mesher (src/surface/delaunay2d.hpp), against
// CGAL's Delaunay_triangulation_2 (random points in general position: the Delaunay
// triangulation is unique) and against the definition (cocircular sets, where many are
// valid: every edge locally Delaunay by the exact in-circle test, CCW triangles, a convex
// hull, Euler's formula, brute-force empty circles).
#include "delaunay2d.hpp"

#include <gtest/gtest.h>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "exact_predicates.hpp"
#include "hilbert_order.hpp"

namespace aimpath::surface::detail {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triple = std::array<std::uint32_t, 3>;

std::vector<Point2> random_points(std::size_t n, std::uint32_t seed, double lo = 0.0, double hi = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<Point2> points(n);
  for (Point2& p : points) p = {u(rng), u(rng)};
  return points;
}

std::vector<Point2> in_hilbert_order(const std::vector<Point2>& points) {
  const std::vector<std::uint32_t> order =
      hilbert_order(points.size(), [&](std::size_t i) { return std::pair(points[i].x, points[i].y); });
  std::vector<Point2> sorted;
  for (std::uint32_t i : order) sorted.push_back(points[i]);
  return sorted;
}

Triple sorted_triple(Triple t) {
  std::sort(t.begin(), t.end());
  return t;
}

std::set<Triple> finite_triples(const Triangulation2& t) {
  std::set<Triple> triples;
  for (const Triangle2& tri : t.triangles) {
    if (!Triangulation2::is_ghost(tri)) triples.insert(sorted_triple(tri.v));
  }
  return triples;
}

// CGAL's Delaunay triangulation of the same points, as sorted input-index triples (of
// points with the same position CGAL keeps the first; the inputs of this comparison have
// none).
std::set<Triple> cgal_triples(const std::vector<Point2>& points) {
  using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
  using Tds = CGAL::Triangulation_data_structure_2<Vb>;
  using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
  std::vector<std::pair<Kernel::Point_2, std::uint32_t>> input;
  for (std::uint32_t i = 0; i < points.size(); ++i) input.emplace_back(Kernel::Point_2(points[i].x, points[i].y), i);
  const Delaunay dt(input.begin(), input.end());
  std::set<Triple> triples;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    triples.insert(sorted_triple({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()}));
  }
  return triples;
}

// Twice the signed area, in long double (the area comparisons' reference).
long double cross(const Point2& o, const Point2& a, const Point2& b) {
  return static_cast<long double>(a.x - o.x) * (b.y - o.y) - static_cast<long double>(a.y - o.y) * (b.x - o.x);
}

// Area of the convex hull (Andrew's monotone chain with exact orientation).
long double hull_area(std::vector<Point2> points) {
  std::sort(points.begin(), points.end(), [](const Point2& a, const Point2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  std::vector<Point2> hull;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t start = hull.size();
    for (const Point2& p : points) {
      while (hull.size() >= start + 2 && orientation(hull[hull.size() - 2], hull.back(), p) <= 0) hull.pop_back();
      hull.push_back(p);
    }
    hull.pop_back();
    std::reverse(points.begin(), points.end());
  }
  long double area = 0;
  for (std::size_t i = 1; i + 1 < hull.size(); ++i) area += cross(hull[0], hull[i], hull[i + 1]);
  return area / 2;
}

// Everything a Delaunay triangulation with ghosts must satisfy, checked by definition.
void expect_valid(const Triangulation2& t, const std::vector<Point2>& points) {
  ASSERT_FALSE(t.empty());
  const std::size_t n = points.size();
  ASSERT_EQ(t.vertex_of.size(), n);
  // vertex_of: each point's vertex is the highest index with its position.
  std::map<std::pair<double, double>, std::uint32_t> holder;
  for (std::uint32_t i = 0; i < n; ++i) holder[{points[i].x, points[i].y}] = i;
  for (std::uint32_t i = 0; i < n; ++i) ASSERT_EQ(t.vertex_of[i], holder.at({points[i].x, points[i].y})) << i;
  EXPECT_EQ(t.vertices, holder.size());

  std::set<std::uint32_t> used;
  std::size_t ghosts = 0;
  long double area = 0;
  for (std::uint32_t k = 0; k < t.triangles.size(); ++k) {
    const Triangle2& tri = t.triangles[k];
    const auto infinite = std::count(tri.v.begin(), tri.v.end(), kInfiniteVertex);
    ASSERT_LE(infinite, 1);
    for (std::uint32_t i = 0; i < 3; ++i) {
      // Adjacency is symmetric and the shared edge is the same, reversed.
      const std::uint32_t corner = tri.adjacent[i];
      const Triangle2& other = t.triangles[corner / 3];
      ASSERT_EQ(other.adjacent[corner % 3], 3 * k + i);
      ASSERT_EQ(other.v[(corner % 3 + 1) % 3], tri.v[(i + 2) % 3]);
      ASSERT_EQ(other.v[(corner % 3 + 2) % 3], tri.v[(i + 1) % 3]);
    }
    if (infinite == 1) {
      ++ghosts;
      // A hull edge x -> y: no point strictly beyond it (the hull is convex).
      const std::size_t g = static_cast<std::size_t>(std::find(tri.v.begin(), tri.v.end(), kInfiniteVertex) - tri.v.begin());
      const Point2& x = points[tri.v[(g + 1) % 3]];
      const Point2& y = points[tri.v[(g + 2) % 3]];
      for (const Point2& p : points) ASSERT_LE(orientation(x, y, p), 0);
      continue;
    }
    for (std::uint32_t v : tri.v) {
      ASSERT_LT(v, n);
      ASSERT_EQ(t.vertex_of[v], v);  // triangles name the holders
      used.insert(v);
    }
    const Point2 &a = points[tri.v[0]], &b = points[tri.v[1]], &c = points[tri.v[2]];
    ASSERT_GT(orientation(a, b, c), 0) << "triangle " << k;
    area += cross(a, b, c) / 2;
    // Every edge with a finite triangle beyond is locally Delaunay.
    for (std::uint32_t i = 0; i < 3; ++i) {
      const std::uint32_t corner = tri.adjacent[i];
      const std::uint32_t apex = t.triangles[corner / 3].v[corner % 3];
      if (apex != kInfiniteVertex) {
        ASSERT_LE(in_circle(a, b, c, points[apex]), 0) << "triangle " << k << " edge " << i;
      }
    }
  }
  EXPECT_EQ(used.size(), holder.size());  // every vertex in a triangle
  // Euler with ghosts: 2V − 2 triangles in all, 2V − 2 − h finite ones.
  EXPECT_EQ(t.triangles.size(), 2 * holder.size() - 2);
  EXPECT_EQ(t.finite_triangles(), 2 * holder.size() - 2 - ghosts);
  // The triangles tile the convex hull. Relative tolerance: the long double sum of
  // ~2n rounded cross products.
  constexpr long double kAreaRelTol = 1e-12L;
  const long double hull = hull_area(points);
  EXPECT_NEAR(static_cast<double>(area / hull), 1.0, static_cast<double>(kAreaRelTol));
  // Every vertex's fan closes around it (ghosts included), through vertex_triangle.
  for (std::uint32_t v : used) {
    std::size_t fan = 0;
    for_each_incident(t, v, [&](std::uint32_t tri, int k) {
      ASSERT_EQ(t.triangles[tri].v[static_cast<std::size_t>(k)], v);
      ++fan;
    });
    ASSERT_GE(fan, 2u);
  }
}

// Whether every point lies on one line (or in one place), by exact orientation.
bool all_collinear(const std::vector<Point2>& points) {
  const auto other = std::find_if(points.begin(), points.end(), [&](const Point2& p) { return p.x != points[0].x || p.y != points[0].y; });
  if (other == points.end()) return true;
  return std::all_of(points.begin(), points.end(), [&](const Point2& p) { return orientation(points[0], *other, p) == 0; });
}

// No point strictly inside any triangle's circumcircle (brute force, exact in-circle).
void expect_empty_circles(const Triangulation2& t, const std::vector<Point2>& points) {
  for (const Triangle2& tri : t.triangles) {
    if (Triangulation2::is_ghost(tri)) continue;
    for (const Point2& p : points) ASSERT_LE(in_circle(points[tri.v[0]], points[tri.v[1]], points[tri.v[2]], p), 0);
  }
}

TEST(Delaunay2d, PredicatesAgreeWithCgalNearDegeneracy) {
  // Shewchuk's classic: points within a few ulps of the line y = x, where the float
  // determinant's sign is noise; and points within ulps of the unit circle.
  std::size_t checked = 0;
  for (int i = 0; i < 64; ++i) {
    for (int j = 0; j < 64; ++j) {
      const Point2 p{std::nextafter(0.5, 1.0) + i * 0x1p-53, 0.5 + j * 0x1p-53};
      const Point2 q{12.0, 12.0}, r{24.0, 24.0};
      EXPECT_EQ(orientation(p, q, r), static_cast<int>(CGAL::orientation(Kernel::Point_2(p.x, p.y), Kernel::Point_2(q.x, q.y),
                                                                         Kernel::Point_2(r.x, r.y))));
      const Point2 a{1, 0}, b{0, 1}, c{-1, 0};
      const Point2 d{std::sqrt(0.5) + (i - 32) * 0x1p-54, -std::sqrt(0.5) + (j - 32) * 0x1p-54};
      EXPECT_EQ(in_circle(a, b, c, d),
                static_cast<int>(CGAL::side_of_oriented_circle(Kernel::Point_2(a.x, a.y), Kernel::Point_2(b.x, b.y),
                                                               Kernel::Point_2(c.x, c.y), Kernel::Point_2(d.x, d.y))));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 64u * 64u);
  // Exact zeros: collinear and cocircular grid points.
  EXPECT_EQ(orientation({0.1, 0.1}, {0.2, 0.2}, {0.3, 0.3}),
            static_cast<int>(CGAL::orientation(Kernel::Point_2(0.1, 0.1), Kernel::Point_2(0.2, 0.2), Kernel::Point_2(0.3, 0.3))));
  EXPECT_EQ(orientation({0, 0}, {1, 1}, {3, 3}), 0);
  EXPECT_EQ(in_circle({0, 0}, {1, 0}, {1, 1}, {0, 1}), 0);
  EXPECT_GT(in_circle({0, 0}, {1, 0}, {0, 1}, {0.5, 0.5}), 0);
  EXPECT_LT(in_circle({0, 0}, {1, 0}, {0, 1}, {2, 2}), 0);
  // Tiny and huge magnitudes, where the float filter must give up (subnormal, overflow).
  EXPECT_EQ(orientation({0, 0}, {1e-200, 0}, {0, 1e-200}), 1);
  EXPECT_EQ(orientation({0, 0}, {1e200, 0}, {0, 1e200}), 1);
  EXPECT_EQ(in_circle({0, 0}, {1e-100, 0}, {0, 1e-100}, {5e-101, 5e-101}), 1);
  EXPECT_EQ(in_circle({0, 0}, {1e100, 0}, {0, 1e100}, {5e99, 5e99}), 1);
}

// ---- The exact stages (exact_predicates.hpp) against CGAL's exact predicates ----------

int cgal_orientation(const Point2& a, const Point2& b, const Point2& c) {
  return static_cast<int>(CGAL::orientation(Kernel::Point_2(a.x, a.y), Kernel::Point_2(b.x, b.y), Kernel::Point_2(c.x, c.y)));
}

int cgal_in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  return static_cast<int>(CGAL::side_of_oriented_circle(Kernel::Point_2(a.x, a.y), Kernel::Point_2(b.x, b.y),
                                                        Kernel::Point_2(c.x, c.y), Kernel::Point_2(d.x, d.y)));
}

// Compares both predicates with CGAL on every permutation-free call it is given, keeping
// the counts of the stages that decided and of the exact zeros met.
struct PredicateCheck {
  PredicateCounts counts;
  std::size_t orient_calls = 0, in_circle_calls = 0, zeros = 0, mismatches = 0;

  void orient(const Point2& a, const Point2& b, const Point2& c) {
    const int ours = orientation(a, b, c, counts);
    const int cgal = cgal_orientation(a, b, c);
    ++orient_calls;
    zeros += cgal == 0 ? 1 : 0;
    if (ours != cgal && ++mismatches <= 5) {
      ADD_FAILURE() << std::hexfloat << "orientation (" << a.x << ", " << a.y << ") (" << b.x << ", " << b.y << ") (" << c.x
                    << ", " << c.y << "): " << ours << " vs CGAL " << cgal;
    }
  }
  void circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
    const int ours = in_circle(a, b, c, d, counts);
    const int cgal = cgal_in_circle(a, b, c, d);
    ++in_circle_calls;
    zeros += cgal == 0 ? 1 : 0;
    if (ours != cgal && ++mismatches <= 5) {
      ADD_FAILURE() << std::hexfloat << "in_circle (" << a.x << ", " << a.y << ") (" << b.x << ", " << b.y << ") (" << c.x
                    << ", " << c.y << ") (" << d.x << ", " << d.y << "): " << ours << " vs CGAL " << cgal;
    }
  }
  std::size_t expansion_decided() const { return counts.stage_integer + counts.stage_b + counts.stage_exact; }
};

// x moved by k ulps (k may be negative).
double ulps(double x, int k) {
  for (int i = 0; i < std::abs(k); ++i) x = std::nextafter(x, k > 0 ? HUGE_VAL : -HUGE_VAL);
  return x;
}

TEST(Delaunay2dPredicates, ExactGridsMatchCgalAndStayInTheExpansionStages) {
  // (a) Points of an exact grid offset + h·(i, j), i, j < 1000, in windows of 4×4 around a
  // random cell: each cell's corners are cocircular (exactly when h·i is exact), rows,
  // columns and diagonals collinear.
  std::mt19937 rng(20261215);
  std::uniform_int_distribution<int> cell(0, 995), near(0, 3);
  PredicateCheck check;
  for (const double h : {0.01, 0.1, 1.0, 0.3}) {
    for (const double offset : {0.0, 1e3, 1e6}) {
      auto at = [&](int i, int j) { return Point2{offset + h * i, offset + h * j}; };
      for (int trial = 0; trial < 6000; ++trial) {
        const int i = cell(rng), j = cell(rng);
        // The cell's corners, counter-clockwise, then the fourth against the circle.
        check.circle(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
        check.circle(at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        Point2 p[4];
        for (Point2& q : p) q = at(i + near(rng), j + near(rng));
        check.circle(p[0], p[1], p[2], p[3]);
        check.orient(p[0], p[1], p[2]);
        const int k = 1 + near(rng);
        check.orient(at(i, j), at(i + k, j + k), at(i + 2 * k, j + 2 * k));  // a diagonal
        check.orient(at(i, j), at(i + k, j), at(i + 3, j));                   // a row
      }
    }
  }
  EXPECT_EQ(check.mismatches, 0u);
  EXPECT_EQ(check.orient_calls + check.in_circle_calls, 4u * 3u * 6000u * 6u);
  EXPECT_GT(check.zeros, 50000u);  // the degenerate cases the stages are for
  // The new stages, not CGAL, decide what the filter cannot: all of it on grids.
  EXPECT_GT(check.counts.undecided_by_filter, 100000u);
  EXPECT_EQ(check.counts.cgal, 0u);
  EXPECT_EQ(check.expansion_decided(), check.counts.undecided_by_filter);
  // Nearby grid coordinates differ exactly (Sterbenz), on one scale: the integer stage
  // decides nearly all.
  EXPECT_GT(check.counts.stage_integer, 0.99 * static_cast<double>(check.counts.undecided_by_filter));
}

TEST(Delaunay2dPredicates, PerturbedCocircularAndNearCollinearMatchCgal) {
  // (b) The 20 integer points at radius 25 (cocircular), scaled and offset, one
  // coordinate of one point moved by ±1..4 ulps.
  std::vector<Point2> circle;
  for (const auto& [u, v] : std::vector<std::pair<double, double>>{{7, 24}, {15, 20}, {25, 0}}) {
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        circle.push_back({sx * u, sy * v});
        circle.push_back({sx * v, sy * u});
      }
    }
  }
  std::mt19937 rng(77);
  std::uniform_int_distribution<std::size_t> pick(0, circle.size() - 1);
  std::uniform_int_distribution<int> shift(1, 4), which(0, 3), coin(0, 1);
  PredicateCheck check;
  for (const double scale : {1.0, 0.1, 1e-3, 0.3}) {
    for (const double offset : {0.0, 1e3, 1e6}) {
      for (int trial = 0; trial < 8000; ++trial) {
        Point2 p[4];
        for (Point2& q : p) {
          const Point2& c = circle[pick(rng)];
          q = {offset + scale * c.x, offset - scale * c.y};
        }
        Point2& moved = p[which(rng)];
        double& x = coin(rng) != 0 ? moved.x : moved.y;
        x = ulps(x, coin(rng) != 0 ? shift(rng) : -shift(rng));
        check.circle(p[0], p[1], p[2], p[3]);
      }
    }
  }
  // (c) Near-collinear triples: on the line through o with direction (1, m), at offsets
  // up to 1e15, one coordinate moved by ±1..4 ulps (or not at all).
  std::uniform_real_distribution<double> t(-100.0, 100.0);
  for (const double offset : {1e6, 1e9, 1e12, 1e15}) {
    for (const double m : {1.0, 0.5, 1.0 / 3.0, 7.0, -2.5}) {
      for (int trial = 0; trial < 4000; ++trial) {
        Point2 p[3];
        for (Point2& q : p) {
          const double s = std::round(t(rng) * 64) / 64;
          q = {offset + s, offset + m * s};
        }
        if (trial % 4 != 0) {
          Point2& moved = p[which(rng) % 3];
          double& x = coin(rng) != 0 ? moved.x : moved.y;
          x = ulps(x, coin(rng) != 0 ? shift(rng) : -shift(rng));
        }
        check.orient(p[0], p[1], p[2]);
      }
    }
  }
  // Exactly collinear points whose differences round (magnitudes far apart): the stage-B
  // determinant is zero but the true one need not be, so the exact stage decides.
  for (int k = 1; k <= 2000; ++k) {
    const double a = 0.1 * k, b = 1e17 + 64.0 * k, c = 3.3 / k;
    check.orient({a, a}, {b, b}, {c, c});
    check.orient({a, 3 * a}, {b, ulps(3 * b, k % 5 - 2)}, {c, 3 * c});
    check.circle({a, 0.5}, {-b, 0.25}, {c, -0.125}, {0.75 * a, ulps(c, k % 7 - 3)});
  }
  EXPECT_EQ(check.mismatches, 0u);
  EXPECT_EQ(check.orient_calls + check.in_circle_calls, 4u * 3u * 8000u + 4u * 5u * 4000u + 3u * 2000u);
  EXPECT_GT(check.zeros, 5000u);
  // A 0 coordinate moved by ulps is subnormal, out of the expansions' range: CGAL's.
  EXPECT_LT(check.counts.cgal, check.counts.undecided_by_filter / 10);
  EXPECT_GT(check.counts.stage_exact, 1000u);  // the exact stage is exercised, not only B
  EXPECT_GT(check.counts.stage_b, 100u);
  EXPECT_GT(check.counts.stage_integer, 10000u);
}

TEST(Delaunay2dPredicates, RandomAndExtremeMagnitudesMatchCgal) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> small(-3, 3);
  PredicateCheck check;
  auto random_point = [&](int kind, double scale) {
    if (kind == 0) return Point2{scale * u(rng), scale * u(rng)};
    return Point2{scale * small(rng), scale * small(rng)};  // a coarse lattice: degeneracies
  };
  // (d) Random points, and (e) the same at tiny and huge magnitudes: inside the
  // expansions' range (2^-190, 2^190), at its ends, and outside it (CGAL's), down to
  // subnormal differences and up to where products overflow.
  const std::vector<double> scales = {1.0,     1e-5,       1e5,        0x1p-190, 0x1p190, 0x1p-200, 0x1p200, 0x1p-210,
                                      0x1p210, 1e-150,     1e150,      1e-300,   1e300,   0x1p-1070, 1e-320, 1e-310};
  for (const double scale : scales) {
    for (int kind = 0; kind < 2; ++kind) {
      for (int trial = 0; trial < 3000; ++trial) {
        Point2 p[4];
        for (Point2& q : p) q = random_point(kind, scale);
        check.orient(p[0], p[1], p[2]);
        check.circle(p[0], p[1], p[2], p[3]);
      }
    }
  }
  // Subnormal differences next to a normal offset: points ulps apart at 2^-1000.
  for (int trial = 0; trial < 3000; ++trial) {
    Point2 p[4];
    for (Point2& q : p) q = {ulps(0x1p-1000, small(rng)), ulps(-0x1p-1000, small(rng))};
    check.orient(p[0], p[1], p[2]);
    check.circle(p[0], p[1], p[2], p[3]);
  }
  // Exact differences too far apart in scale for the integer stage (0, 2^-70, 1, 2^40
  // times small integers): stage B's expansion, exact there, decides.
  std::uniform_int_distribution<int> level(0, 3);
  const double levels[4] = {0.0, 0x1p-70, 1.0, 0x1p40};
  const std::size_t b_before = check.counts.stage_b;
  for (int trial = 0; trial < 3000; ++trial) {
    Point2 p[4];
    for (Point2& q : p) q = {levels[level(rng)] * small(rng), levels[level(rng)] * small(rng)};
    check.orient(p[0], p[1], p[2]);
    check.circle(p[0], p[1], p[2], p[3]);
  }
  EXPECT_GT(check.counts.stage_b - b_before, 100u);
  EXPECT_EQ(check.mismatches, 0u);
  EXPECT_EQ(check.orient_calls + check.in_circle_calls, (scales.size() * 2 * 3000 + 2 * 3000) * 2);
  EXPECT_GT(check.zeros, 10000u);
  EXPECT_GT(check.counts.cgal, 1000u);        // out of range: CGAL decides
  EXPECT_GT(check.expansion_decided(), 1000u);  // in range: the expansions
}

TEST(Delaunay2dPredicates, ExactStagesAloneMatchCgal) {
  // The stages after the filter called directly (with the filter's permanent), also on
  // inputs the filter would decide: random and lattice points at several scales and
  // offsets, coordinates spread over 2^40 (so that differences round: the exact stage).
  std::mt19937 rng(31337);
  std::uniform_int_distribution<int> small(-3, 3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::size_t calls = 0, mismatches = 0, by_stage[3] = {0, 0, 0};
  for (int trial = 0; trial < 60000; ++trial) {
    const double scale = trial % 3 == 0 ? 0.1 : trial % 3 == 1 ? 1e5 : 0x1p-100;
    const double offset = trial % 5 == 0 ? 1e6 : 0.0;
    double c[8];
    for (double& x : c) {
      x = trial % 2 != 0 ? offset + scale * small(rng) : offset + scale * u(rng) * std::ldexp(1.0, static_cast<int>(rng() % 40));
    }
    const double o_permanent = std::abs((c[0] - c[4]) * (c[3] - c[5])) + std::abs((c[1] - c[5]) * (c[2] - c[4]));
    const double adx = c[0] - c[6], ady = c[1] - c[7], bdx = c[2] - c[6], bdy = c[3] - c[7], cdx = c[4] - c[6], cdy = c[5] - c[7];
    const double c_permanent = (std::abs(bdx * cdy) + std::abs(cdx * bdy)) * (adx * adx + ady * ady) +
                               (std::abs(cdx * ady) + std::abs(adx * cdy)) * (bdx * bdx + bdy * bdy) +
                               (std::abs(adx * bdy) + std::abs(bdx * ady)) * (cdx * cdx + cdy * cdy);
    expansion::Stage so{}, sc{};
    const int o = expansion::orient(c[0], c[1], c[2], c[3], c[4], c[5], o_permanent, so);
    const int i = expansion::in_circle(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c_permanent, sc);
    const Point2 a{c[0], c[1]}, b{c[2], c[3]}, cc{c[4], c[5]}, d{c[6], c[7]};
    mismatches += (o != cgal_orientation(a, b, cc) ? 1 : 0) + (i != cgal_in_circle(a, b, cc, d) ? 1 : 0);
    ++by_stage[static_cast<int>(so)], ++by_stage[static_cast<int>(sc)];
    calls += 2;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(calls, 120000u);
  for (std::size_t n : by_stage) EXPECT_GT(n, 500u);  // every stage exercised
}

// A tiny, nearly collinear triple (differences ~2^-512: their products underflow) with a
// far fourth point (lift ~2^400): Shewchuk's static bound alone, with only the permanent
// checked against underflow, gave these three the wrong sign; the filter must now leave
// them to the exact stages. Found by a seeded search against CGAL; a sweep of such
// configurations follows.
TEST(Delaunay2dPredicates, FilterIsSoundWhenProductsUnderflow) {
  const double cases[3][8] = {
      {-0x1.44e4b1080ae2ep+206, -0x1.e6250aaaca1a6p+205, 0x1.724e5c5d3148p-515, -0x1.0532c7c9386fbp-518, 0x0p+0, 0x0p+0,
       -0x1.badc428e308e8p-512, 0x1.3860074888e32p-515},
      {0x0p+0, 0x0p+0, -0x1.74d448ea12f8p-511, -0x1.564fff77d9fc5p-511, 0x1.5881f78d843ap+147, 0x1.e68b0e0abacfep+151,
       -0x1.73e4c865bd4p-516, -0x1.5574197dc9b31p-516},
      {-0x1.56e70ea9de1eap+231, 0x1.48c62b1d9e006p+232, 0x0p+0, 0x0p+0, -0x1.94952dd6e0835p-514, 0x1.4709fd9546117p-514,
       0x1.df93db40ff5ecp-514, -0x1.83a8fbe86b868p-514}};
  for (const auto& c : cases) {
    const Point2 a{c[0], c[1]}, b{c[2], c[3]}, cc{c[4], c[5]}, d{c[6], c[7]};
    EXPECT_EQ(in_circle(a, b, cc, d), cgal_in_circle(a, b, cc, d));
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::size_t mismatches = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const double s = std::ldexp(1.0, -static_cast<int>(500 + rng() % 80));
    const double far = std::ldexp(1.0, static_cast<int>(rng() % 300));
    const double k = u(rng);
    Point2 p[4] = {{far * u(rng), far * u(rng)}, {s * u(rng), 0.0}, {s * u(rng), 0.0}, {0.0, 0.0}};
    p[1].y = p[1].x * k;
    p[2].y = p[2].x * k * (1.0 + u(rng) * std::ldexp(1.0, -static_cast<int>(rng() % 60)));
    std::shuffle(p, p + 4, rng);
    mismatches += in_circle(p[0], p[1], p[2], p[3]) != cgal_in_circle(p[0], p[1], p[2], p[3]) ? 1 : 0;
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(Delaunay2dPredicates, TriangulatedGridIsDecidedByTheExpansions) {
  // The whole triangulation of an exact 200×150 grid: the filter fails on the cells'
  // diagonals; no call reaches CGAL.
  for (const auto& [h, offset] : std::vector<std::pair<double, double>>{{1.0, 0.0}, {0.01, 0.0}, {0.5, 1e6}}) {
    std::vector<Point2> grid;
    for (int j = 0; j < 150; ++j) {
      for (int i = 0; i < 200; ++i) grid.push_back({offset + h * i, offset + h * j});
    }
    const std::vector<Point2> points = in_hilbert_order(grid);
    const Triangulation2 t = triangulate(points.data(), points.size());
    EXPECT_EQ(t.finite_triangles(), 2u * 199u * 149u) << "h " << h;
    EXPECT_GT(t.counts.undecided_by_filter, 199u * 149u / 2) << "h " << h;  // at least half the cells
    EXPECT_EQ(t.counts.stage_integer + t.counts.stage_b + t.counts.stage_exact + t.counts.cgal, t.counts.undecided_by_filter);
    EXPECT_GT(t.counts.stage_integer, t.counts.undecided_by_filter / 3) << "h " << h;
    EXPECT_EQ(t.counts.cgal, 0u) << "h " << h;
  }
}

TEST(Delaunay2d, RandomPointsMatchCgal) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const std::vector<Point2> points = random_points(seed == 1 ? 20000 : 3000, seed);
    const Triangulation2 t = triangulate(points.data(), points.size());
    expect_valid(t, points);
    EXPECT_EQ(finite_triples(t), cgal_triples(points)) << "seed " << seed;
  }
}

TEST(Delaunay2d, HilbertOrderedPointsMatchCgal) {
  // The mesher's case: jittered seabed-like points in Hilbert order.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<Point2> points;
  for (int j = 0; j < 150; ++j) {
    for (int i = 0; i < 150; ++i) points.push_back({0.05 * (i + jitter(rng)), 0.05 * (j + jitter(rng))});
  }
  points = in_hilbert_order(points);
  const Triangulation2 t = triangulate(points.data(), points.size());
  expect_valid(t, points);
  EXPECT_EQ(finite_triples(t), cgal_triples(points));
}

TEST(Delaunay2d, BrioOrderedPointsMatchCgal) {
  // The mesher's insertion order (hilbert_order.hpp: brio_order, three
  // rounds at this size), over more triangles than one growth chunk of the triangle array
  // (2·60000 > several × 2^15), with copies of some points (the last copy holds the vertex).
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<Point2> points;
  for (int j = 0; j < 240; ++j) {
    for (int i = 0; i < 250; ++i) points.push_back({0.01 * (i + jitter(rng)), 0.01 * (j + jitter(rng))});
  }
  ASSERT_EQ(brio_last_round(points.size()), 2u);
  const std::vector<Point2> unique = points;
  for (std::uint32_t i = 0; i < 500; ++i) points.push_back(points[(i * 7919u) % unique.size()]);
  const std::vector<std::uint32_t> order =
      brio_order(points.size(), [&](std::size_t i) { return std::pair(points[i].x, points[i].y); });
  std::vector<Point2> sorted;
  std::vector<std::uint32_t> source;  // input index by place
  for (std::uint32_t i : order) sorted.push_back(points[i]), source.push_back(i);
  const Triangulation2 t = triangulate(sorted.data(), sorted.size());
  expect_valid(t, sorted);
  // Each point's vertex is held by the place of its last copy in the input order.
  std::map<std::pair<double, double>, std::uint32_t> last;
  for (std::uint32_t i = 0; i < points.size(); ++i) last[{points[i].x, points[i].y}] = i;
  for (std::uint32_t k = 0; k < sorted.size(); ++k) {
    ASSERT_EQ(source[t.vertex_of[k]], last.at({sorted[k].x, sorted[k].y})) << "place " << k;
  }
  // The triangles, named by the holders' first copies, are CGAL's on the unique points.
  std::set<Triple> mapped;
  for (const Triangle2& tri : t.triangles) {
    if (Triangulation2::is_ghost(tri)) continue;
    Triple s = tri.v;
    for (std::uint32_t& v : s) v = source[v] >= unique.size() ? (source[v] - static_cast<std::uint32_t>(unique.size())) * 7919u % static_cast<std::uint32_t>(unique.size()) : source[v];
    mapped.insert(sorted_triple(s));
  }
  EXPECT_EQ(mapped, cgal_triples(unique));
}

TEST(Delaunay2d, HighDegreeVertexGrowsTheFlipStack) {
  // 400 points on a circle (rounded: nearly cocircular, in convex position), then its
  // centre: inside every circumcircle, so its insertion flips until it sees all 400 (far
  // more than the flip stack's initial 64 entries).
  constexpr int kRim = 400;
  std::vector<Point2> points;
  for (int i = 0; i < kRim; ++i) points.push_back({std::cos(2 * M_PI * i / kRim), std::sin(2 * M_PI * i / kRim)});
  points.push_back({0.0, 0.0});
  const Triangulation2 t = triangulate(points.data(), points.size());
  expect_valid(t, points);
  expect_empty_circles(t, points);
  std::size_t degree = 0;
  for_each_incident(t, kRim, [&](std::uint32_t, int) { ++degree; });
  EXPECT_EQ(degree, static_cast<std::size_t>(kRim));
}

TEST(Delaunay2d, FarFromTheOriginMatchesCgal) {
  // 1e6 m offset, millimetre spacing: the float filter fails often, the exact path decides.
  std::vector<Point2> points = random_points(3000, 11, 0.0, 0.05);
  for (Point2& p : points) p = {p.x + 1e6, p.y - 1e6};
  points = in_hilbert_order(points);
  const Triangulation2 t = triangulate(points.data(), points.size());
  expect_valid(t, points);
  EXPECT_EQ(finite_triples(t), cgal_triples(points));
}

TEST(Delaunay2d, GridsAreDelaunay) {
  // Every cell's corners are cocircular: many valid triangulations, each checked by
  // definition. Integer coordinates (exact), 0.1 spacing (rounded, nearly cocircular),
  // tiny spacing, far from the origin; input in row order and in Hilbert order.
  const std::vector<std::pair<double, double>> scales = {{1.0, 0.0}, {0.1, 0.0}, {1e-9, 0.0}, {0.001, 1e6}, {0.25, -3e5}};
  for (const auto& [h, offset] : scales) {
    std::vector<Point2> grid;
    for (int j = 0; j < 40; ++j) {
      for (int i = 0; i < 30; ++i) grid.push_back({offset + h * i, offset + h * j});
    }
    for (int order = 0; order < 2; ++order) {
      const std::vector<Point2> points = order == 0 ? grid : in_hilbert_order(grid);
      const Triangulation2 t = triangulate(points.data(), points.size());
      expect_valid(t, points);
      EXPECT_EQ(t.finite_triangles(), 2u * 39u * 29u) << "h " << h << " order " << order;
    }
  }
}

TEST(Delaunay2d, CocircularPoints) {
  // All 20 integer points at radius 25 (7²+24² = 15²+20² = 25²), exactly cocircular, with
  // and without the centre; then 12 points at radius 5 inside them.
  std::vector<Point2> circle;
  for (const auto& [a, b] : std::vector<std::pair<int, int>>{{7, 24}, {15, 20}}) {
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        circle.push_back({double(sx * a), double(sy * b)});
        circle.push_back({double(sx * b), double(sy * a)});
      }
    }
  }
  for (const auto& p : std::vector<Point2>{{25, 0}, {-25, 0}, {0, 25}, {0, -25}}) circle.push_back(p);
  ASSERT_EQ(circle.size(), 20u);
  for (int variant = 0; variant < 3; ++variant) {
    std::vector<Point2> points = circle;
    if (variant >= 1) points.push_back({0, 0});
    if (variant == 2) {
      for (const auto& p : std::vector<Point2>{{3, 4}, {4, 3}, {-3, 4}, {-4, 3}, {3, -4}, {4, -3}, {-3, -4}, {-4, -3}, {5, 0}, {-5, 0}, {0, 5}, {0, -5}}) {
        points.push_back(p);
      }
    }
    const Triangulation2 t = triangulate(points.data(), points.size());
    expect_valid(t, points);
    expect_empty_circles(t, points);
  }
}

TEST(Delaunay2d, SmallSetsHaveEmptyCircles) {
  for (std::uint32_t seed = 0; seed < 200; ++seed) {
    const std::size_t n = 3 + seed % 40;
    std::vector<Point2> points = random_points(n, 100 + seed);
    if (seed % 3 == 1) {  // snapped to a coarse lattice: collinear and cocircular subsets
      for (Point2& p : points) p = {std::round(p.x * 6) / 6, std::round(p.y * 6) / 6};
    }
    const Triangulation2 t = triangulate(points.data(), points.size());
    if (t.empty()) {
      EXPECT_TRUE(all_collinear(points)) << "seed " << seed;
      continue;
    }
    expect_valid(t, points);
    expect_empty_circles(t, points);
  }
}

TEST(Delaunay2d, DuplicatesKeepTheLastIndex) {
  std::vector<Point2> points = random_points(500, 21);
  const std::vector<Point2> unique = points;
  // Copies of some points later in the input, one point three times; and a copy of the
  // first point (which starts the triangulation).
  for (std::uint32_t i : {3u, 17u, 17u, 250u, 0u, 499u}) points.push_back(points[i]);
  const Triangulation2 t = triangulate(points.data(), points.size());
  expect_valid(t, points);  // checks vertex_of against the highest index of each position
  EXPECT_EQ(t.vertex_of[17], 502u);
  EXPECT_EQ(t.vertex_of[501], 502u);
  EXPECT_EQ(t.vertex_of[0], 504u);
  EXPECT_EQ(t.vertex_of[499], 505u);
  EXPECT_EQ(t.vertices, 500u);
  // The same triangles as without the copies, once holders are mapped back.
  std::set<Triple> mapped;
  const std::map<std::uint32_t, std::uint32_t> original = {{500, 3}, {502, 17}, {503, 250}, {504, 0}, {505, 499}};
  for (const Triangle2& tri : t.triangles) {
    if (Triangulation2::is_ghost(tri)) continue;
    Triple s = tri.v;
    for (std::uint32_t& v : s) {
      if (const auto it = original.find(v); it != original.end()) v = it->second;
    }
    mapped.insert(sorted_triple(s));
  }
  EXPECT_EQ(mapped, cgal_triples(unique));

  // Duplicates at the start: the first points all equal.
  std::vector<Point2> start = {{1, 1}, {1, 1}, {1, 1}, {2, 1}, {2, 1}, {1, 2}, {1, 1}, {3, 3}};
  const Triangulation2 s = triangulate(start.data(), start.size());
  expect_valid(s, start);
  EXPECT_EQ(s.vertex_of[0], 6u);
  EXPECT_EQ(s.vertex_of[3], 4u);
}

TEST(Delaunay2d, CollinearStart) {
  // The first 50 points on one line (in both directions from the first), then points off it.
  std::vector<Point2> points;
  for (int i = 0; i < 50; ++i) points.push_back({0.5 + 0.01 * (i % 2 == 0 ? i : -i), 0.25 + 0.02 * (i % 2 == 0 ? i : -i)});
  const std::vector<Point2> more = random_points(300, 31);
  points.insert(points.end(), more.begin(), more.end());
  const Triangulation2 t = triangulate(points.data(), points.size());
  expect_valid(t, points);
  expect_empty_circles(t, points);

  // Only one point off the line, last.
  std::vector<Point2> line;
  for (int i = 0; i < 20; ++i) line.push_back({double(i), 2.0 * i});
  line.push_back({5.0, -3.0});
  const Triangulation2 fan = triangulate(line.data(), line.size());
  expect_valid(fan, line);
  EXPECT_EQ(fan.finite_triangles(), 19u);
}

TEST(Delaunay2d, AllCollinearOrTooFewIsEmpty) {
  // Exact binary fractions, so that the points are exactly on one line.
  std::vector<Point2> line;
  for (int i = 0; i < 100; ++i) line.push_back({0.125 * i, -0.375 * i + 2});
  ASSERT_TRUE(all_collinear(line));
  EXPECT_TRUE(triangulate(line.data(), line.size()).empty());
  const std::vector<Point2> same(10, Point2{3, 4});
  EXPECT_TRUE(triangulate(same.data(), same.size()).empty());
  const std::vector<Point2> two = {{0, 0}, {1, 1}};
  EXPECT_TRUE(triangulate(two.data(), two.size()).empty());
  EXPECT_TRUE(triangulate(nullptr, 0).empty());
  const std::vector<Point2> three = {{0, 0}, {1, 0}, {0, 1}};
  const Triangulation2 t = triangulate(three.data(), three.size());
  expect_valid(t, three);
  EXPECT_EQ(t.triangles.size(), 4u);  // one triangle and three ghosts
}

TEST(Delaunay2d, PointsOnHullAndInteriorEdges) {
  // A square, then points exactly on its sides (hull edges) and on its diagonals (which
  // are interior edges of some triangulation), then on the new edges.
  std::vector<Point2> points = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};
  for (int i = 1; i < 4; ++i) {
    points.push_back({double(i), 0});
    points.push_back({4, double(i)});
    points.push_back({double(i), 4});
    points.push_back({0, double(i)});
    points.push_back({double(i), double(i)});
    points.push_back({double(i), 4.0 - i});
  }
  for (int i = 1; i < 8; ++i) points.push_back({0.5 * i, 0});  // halves of the bottom hull edges
  const Triangulation2 t = triangulate(points.data(), points.size());
  expect_valid(t, points);
  expect_empty_circles(t, points);
  // Points beyond the hull on the line of a hull edge, and collinear hull runs growing.
  std::vector<Point2> run = {{0, 0}, {1, 0}, {0, 1}};
  for (int i = 2; i < 12; ++i) run.push_back({double(i), 0});
  for (int i = 2; i < 12; ++i) run.push_back({0, double(i)});
  for (int i = 1; i < 11; ++i) run.push_back({double(-i), 0});
  const Triangulation2 r = triangulate(run.data(), run.size());
  expect_valid(r, run);
  expect_empty_circles(r, run);
}

}  // namespace
}  // namespace aimpath::surface::detail
