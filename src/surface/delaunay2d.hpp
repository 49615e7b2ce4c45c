// Private: an incremental 2D Delaunay triangulation on flat arrays (the 2.5D mesher's
// core). Points are inserted in the order given (the mesher passes them in BRIO order,
// hilbert_order.hpp: sparse rounds first, each round in Hilbert order, so each is
// located by a short walk from the triangle of the one before), each splits
// the triangle (or the edge, or the ghost triangle outside the hull) it falls in, and
// Lawson flips restore the Delaunay property. The hull is closed by an infinite vertex
// and ghost triangles (as in CGAL and Shewchuk's Triangle): no finite super-triangle,
// so the triangulation is Delaunay up to the hull.
//
// Predicates are exact: orientation and in-circle first in floating point with
// Shewchuk's static error bound (stage A of orient2d / incircle); where that cannot
// decide, our exact stages (exact_predicates.hpp: 256-bit integers where the coordinate
// differences are exact and on one scale, as on grids; else Shewchuk's expansion
// arithmetic, stage B, then the exact differences' determinant); and for coordinates
// outside that arithmetic's range (0 or magnitudes in [2^-200, 2^200]), CGAL's filtered
// exact predicates (Epick: interval arithmetic, then exact). No epsilon anywhere, so
// grids and other cocircular sets are safe.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace aimpath::surface::detail {

/// Which stage decided the predicate calls the float filter (stage A) could not: counts
/// for diagnostics and the tests.
struct PredicateCounts {
  std::size_t undecided_by_filter = 0;  ///< = the sum of the three below
  std::size_t stage_integer = 0;        ///< exact differences on one scale, in 256-bit integers (exact_predicates.hpp)
  std::size_t stage_b = 0;              ///< expansion of the rounded differences (exact_predicates.hpp)
  std::size_t stage_exact = 0;          ///< expansion of the exact differences
  std::size_t cgal = 0;                 ///< CGAL's exact predicates (coordinates out of the expansions' range)
};

/// A point of the plane.
struct Point2 {
  double x;
  double y;
};

/// The infinite vertex of the ghost triangles.
inline constexpr std::uint32_t kInfiniteVertex = UINT32_MAX;

/// A triangle: its vertices counter-clockwise (at most one is kInfiniteVertex: a ghost
/// triangle, whose finite edge is a hull edge with the triangulation on its right), and
/// for each k the corner across the edge opposite v[k]: adjacent[k] = 3·u + j, where u is
/// the neighbour triangle and j the index in u of its vertex opposite that edge.
struct Triangle2 {
  std::array<std::uint32_t, 3> v;
  std::array<std::uint32_t, 3> adjacent;
};

struct Triangulation2 {
  /// Finite and ghost triangles (2·vertices − 2 of them in all). Empty when every point
  /// lies on one line (or there are fewer than three distinct points).
  std::vector<Triangle2> triangles;
  /// For each input point, the vertex it became: the index of the input point that holds
  /// it. Points with the same (x, y) share one vertex, held by the last of them (the
  /// highest index). Vertex ids are input indices, so triangles name input points.
  /// Not filled when triangles is empty.
  std::vector<std::uint32_t> vertex_of;
  /// For each input point that holds a vertex, one triangle incident to it (other
  /// entries unspecified).
  std::vector<std::uint32_t> vertex_triangle;
  /// Number of distinct vertices.
  std::size_t vertices = 0;
  /// Predicate calls the float filter could not decide (counts.undecided_by_filter: how
  /// often the exact stages ran) and which stage decided them (diagnostics).
  PredicateCounts counts;

  bool empty() const { return triangles.empty(); }
  static bool is_ghost(const Triangle2& t) {
    return t.v[0] == kInfiniteVertex || t.v[1] == kInfiniteVertex || t.v[2] == kInfiniteVertex;
  }
  std::size_t finite_triangles() const;
};

/// Largest n triangulate takes (the corners 3·triangle + k of 2n triangles fit 32 bits).
inline constexpr std::size_t kMaxTriangulationPoints = 700'000'000;

/// Delaunay triangulation of the n points xy[0..n) (finite coordinates), inserted in
/// index order (apart from a first collinear run, inserted once three points span the
/// plane). The big arrays are reserved on transparent huge pages. The result is empty()
/// when all points are collinear (or fewer than three are distinct). Throws
/// std::length_error when n > kMaxTriangulationPoints, std::logic_error if an internal
/// bound is exceeded (a bug, never expected), std::bad_alloc.
Triangulation2 triangulate(const Point2* xy, std::size_t n);

/// Calls f(triangle, k) for each triangle (ghosts included) around the vertex v, with k
/// the index of v in it, clockwise from t.vertex_triangle[v]. v must hold a vertex.
template <class F>
void for_each_incident(const Triangulation2& t, std::uint32_t v, F f) {
  const std::uint32_t first = t.vertex_triangle[v];
  std::uint32_t tri = first;
  int k = t.triangles[tri].v[0] == v ? 0 : t.triangles[tri].v[1] == v ? 1 : 2;
  for (std::size_t step = 0; step < t.triangles.size(); ++step) {  // a fan is at most all triangles
    f(tri, k);
    // Across the edge v -> v[k + 1] (opposite v[k + 2]); there v is two after the apex.
    const std::uint32_t corner = t.triangles[tri].adjacent[(k + 2) % 3];
    tri = corner / 3;
    k = static_cast<int>((corner % 3 + 2) % 3);
    if (tri == first) return;
  }
}

/// Exact predicates (exposed for the tests): > 0 when a, b, c turn counter-clockwise,
/// < 0 clockwise, 0 collinear; and > 0 when d lies strictly inside the circle through the
/// counter-clockwise a, b, c, < 0 outside, 0 on it.
/// The counts overloads add to `counts` the stage that decided (nothing when the float
/// filter did).
int orientation(const Point2& a, const Point2& b, const Point2& c);
int in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d);
int orientation(const Point2& a, const Point2& b, const Point2& c, PredicateCounts& counts);
int in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d, PredicateCounts& counts);

}  // namespace aimpath::surface::detail
