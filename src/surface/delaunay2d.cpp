#include "delaunay2d.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "aimpath/core/huge_pages.hpp"
#include "exact_predicates.hpp"

namespace aimpath::surface::detail {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

// Shewchuk, "Adaptive precision floating-point arithmetic and fast robust geometric
// predicates" (1997): with ε = 2^-53, the rounded orient2d determinant has the exact
// sign when |det| > (3 + 16ε)·ε·(|l| + |r|), and incircle's when |det| > (10 + 96ε)·ε
// times its permanent (97ε here, for underflow: in_circle_test). The bounds assume no underflow: below kMinPermanent (products
// may be subnormal) and for inf / NaN (overflow) the filter gives up too. Undecided
// calls go to our exact stages (exact_predicates.hpp), and outside their range to CGAL.
constexpr double kEpsilon = 0x1p-53;
constexpr double kOrientBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;
constexpr double kInCircleBound = (10.0 + 97.0 * kEpsilon) * kEpsilon;  // 97: see in_circle_test
constexpr double kMinPermanent = 1e-250;

int cgal_orientation(const Point2& a, const Point2& b, const Point2& c) {
  return static_cast<int>(CGAL::orientation(Kernel::Point_2(a.x, a.y), Kernel::Point_2(b.x, b.y), Kernel::Point_2(c.x, c.y)));
}

int cgal_in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  return static_cast<int>(CGAL::side_of_oriented_circle(Kernel::Point_2(a.x, a.y), Kernel::Point_2(b.x, b.y),
                                                        Kernel::Point_2(c.x, c.y), Kernel::Point_2(d.x, d.y)));
}

void count(expansion::Stage stage, PredicateCounts& counts) {
  if (stage == expansion::Stage::kInteger) {
    ++counts.stage_integer;
  } else if (stage == expansion::Stage::kB) {
    ++counts.stage_b;
  } else {
    ++counts.stage_exact;
  }
}

// The stages after the float filter, out of line (the filter decides nearly every call).
[[gnu::noinline]] int exact_orientation(const Point2& a, const Point2& b, const Point2& c, double permanent,
                                        PredicateCounts& counts) {
  ++counts.undecided_by_filter;
  using expansion::in_range;
  if (in_range(a.x) && in_range(a.y) && in_range(b.x) && in_range(b.y) && in_range(c.x) && in_range(c.y)) {
    expansion::Stage stage{};
    const int s = expansion::orient(a.x, a.y, b.x, b.y, c.x, c.y, permanent, stage);
    count(stage, counts);
    return s;
  }
  ++counts.cgal;
  return cgal_orientation(a, b, c);
}

[[gnu::noinline]] int exact_in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d, double permanent,
                                      PredicateCounts& counts) {
  ++counts.undecided_by_filter;
  using expansion::in_range;
  if (in_range(a.x) && in_range(a.y) && in_range(b.x) && in_range(b.y) && in_range(c.x) && in_range(c.y) &&
      in_range(d.x) && in_range(d.y)) {
    expansion::Stage stage{};
    const int s = expansion::in_circle(a.x, a.y, b.x, b.y, c.x, c.y, d.x, d.y, permanent, stage);
    count(stage, counts);
    return s;
  }
  ++counts.cgal;
  return cgal_in_circle(a, b, c, d);
}

inline int orient(const Point2& a, const Point2& b, const Point2& c, PredicateCounts& counts) {
  const double left = (a.x - c.x) * (b.y - c.y);
  const double right = (a.y - c.y) * (b.x - c.x);
  const double det = left - right;
  const double permanent = std::abs(left) + std::abs(right);
  const double bound = kOrientBound * permanent;
  if (permanent >= kMinPermanent) {  // false for NaN
    if (det > bound) return 1;
    if (-det > bound) return -1;
  }
  return exact_orientation(a, b, c, permanent, counts);
}

inline int in_circle_test(const Point2& a, const Point2& b, const Point2& c, const Point2& d, PredicateCounts& counts) {
  const double adx = a.x - d.x, ady = a.y - d.y;
  const double bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
  const double a_minor = std::abs(bdxcdy) + std::abs(cdxbdy);
  const double b_minor = std::abs(cdxady) + std::abs(adxcdy);
  const double c_minor = std::abs(adxbdy) + std::abs(bdxady);
  const double permanent = a_minor * alift + b_minor * blift + c_minor * clift;
  const double bound = kInCircleBound * permanent;
  // A product of the second level (a lift, a minor's term) may underflow even when the
  // permanent is large, and its absolute error (< 2^-1074) is then scaled by the third
  // level. With every factor <= 2^940 permanent, the six such errors stay below
  // 2^-131 permanent < ε² permanent, which the bound's 97ε (not Shewchuk's 96ε) covers.
  const double largest = std::max({alift, blift, clift, a_minor, b_minor, c_minor});
  if (permanent >= kMinPermanent && largest <= permanent * 0x1p940) {
    if (det > bound) return 1;
    if (-det > bound) return -1;
  }
  return exact_in_circle(a, b, c, d, permanent, counts);
}

constexpr std::uint32_t kInf = kInfiniteVertex;
static_assert(kMaxTriangulationPoints < (std::size_t{1} << 31) && (kInf >> 31) == 1, "any_infinite tests the top bit");

inline std::uint32_t next3(std::uint32_t k) { return k == 2 ? 0 : k + 1; }
inline std::uint32_t prev3(std::uint32_t k) { return k == 0 ? 2 : k - 1; }

// The hot loops work on raw pointers into the output arrays (the vectors' sizes and data
// pointers are not reloaded after every store), the triangle array grows in chunks of
// kTriangleChunk (zeroed while they fit in cache; reserved for 2n triangles, which a
// triangulation of n points never exceeds, so it does not move), and the flip stack is a
// plain array with its top in a register.
class Builder {
 public:
  Builder(const Point2* xy, std::size_t n, Triangulation2& out) : xy_(xy), n_(n), out_(out) {}

  void run() {
    if (n_ < 3) return;
    // The first triangle: point 0, the first point elsewhere, the first point off their line.
    std::size_t j = 1;
    while (j < n_ && xy_[j].x == xy_[0].x && xy_[j].y == xy_[0].y) ++j;
    if (j == n_) return;
    std::size_t k = j + 1;
    int turn = 0;
    for (; k < n_; ++k) {
      turn = orient(xy_[0], xy_[j], xy_[k], counts_);
      if (turn != 0) break;
    }
    if (k == n_) return;

    reserve_huge(out_.triangles, 2 * n_);
    std::vector<std::uint32_t>& vtri = out_.vertex_triangle;
    reserve_huge(vtri, n_);
    vtri.resize(n_);
    vt_ = vtri.data();
    std::vector<std::uint32_t>& vertex_of = out_.vertex_of;
    reserve_huge(vertex_of, n_);
    vertex_of.resize(n_);
    vof_ = vertex_of.data();
    stack_.resize(64);

    start(0, static_cast<std::uint32_t>(turn > 0 ? j : k), static_cast<std::uint32_t>(turn > 0 ? k : j));
    vof_[0] = 0, vof_[j] = static_cast<std::uint32_t>(j), vof_[k] = static_cast<std::uint32_t>(k);
    vertices_ = 3;
    for (std::size_t i = 1; i < k; ++i) {
      if (i != j) insert(static_cast<std::uint32_t>(i));
    }
    for (std::size_t i = k + 1; i < n_; ++i) insert(static_cast<std::uint32_t>(i));
    out_.triangles.resize(count_);  // drop the unused (zeroed) tail of the last chunk
    resolve_duplicates();
    out_.vertices = vertices_;
    out_.counts = counts_;
  }

 private:
  enum class Where { kInside, kEdge, kVertex, kOutside };
  struct Location {
    Where where;
    std::uint32_t t;
    std::uint32_t k;  // the edge (opposite v[k]) or the vertex v[k]
  };

  static constexpr std::size_t kTriangleChunk = std::size_t{1} << 15;  // 768 KiB of triangles

  // Room for `more` triangles after the count_ in use.
  void ensure(std::uint32_t more) {
    if (count_ + more <= size_) [[likely]] return;
    std::vector<Triangle2>& tri = out_.triangles;
    const std::size_t want = std::size_t{count_} + more;
    std::size_t size = std::min(tri.capacity(), tri.size() + kTriangleChunk);
    if (size < want) size = want + kTriangleChunk;  // never for ≤ 2n triangles (reserved)
    tri.resize(size);
    t_ = tri.data();
    size_ = tri.size();
  }

  // A new triangle index (its storage: ensure()).
  std::uint32_t take() { return count_++; }

  void set_vertex_triangle(std::uint32_t v, std::uint32_t t) {
    if (v != kInf) vt_[v] = t;
  }

  void link(std::uint32_t c, std::uint32_t d) {
    Triangle2* const tr = t_;
    tr[c / 3].adjacent[c % 3] = d;
    tr[d / 3].adjacent[d % 3] = c;
  }
  // link(3·t + k, d), with t and k at hand (no division for that side).
  void link(std::uint32_t t, std::uint32_t k, std::uint32_t d) {
    Triangle2* const tr = t_;
    tr[t].adjacent[k] = d;
    tr[d / 3].adjacent[d % 3] = 3 * t + k;
  }
  // link(3·t + k, 3·u + j): two triangles at hand.
  void link(std::uint32_t t, std::uint32_t k, std::uint32_t u, std::uint32_t j) {
    Triangle2* const tr = t_;
    tr[t].adjacent[k] = 3 * u + j;
    tr[u].adjacent[j] = 3 * t + k;
  }

  void push(std::uint32_t t) {
    if (top_ == stack_.size()) [[unlikely]] stack_.resize(2 * stack_.size());
    stack_[top_++] = t;
  }

  // a, b, c counter-clockwise: the triangle and the three ghosts beyond its edges.
  void start(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    ensure(4);
    count_ = 4;
    Triangle2* const tr = t_;
    tr[0].v = {a, b, c};
    tr[1].v = {c, b, kInf};  // across b -> c
    tr[2].v = {a, c, kInf};  // across c -> a
    tr[3].v = {b, a, kInf};  // across a -> b
    link(0, 3 * 1 + 2), link(1, 3 * 2 + 2), link(2, 3 * 3 + 2);
    link(3 * 1 + 0, 3 * 3 + 1);  // b -> inf
    link(3 * 1 + 1, 3 * 2 + 0);  // inf -> c
    link(3 * 2 + 1, 3 * 3 + 0);  // inf -> a
    vt_[a] = vt_[b] = vt_[c] = 0;
    last_ = 0;
  }

  static int infinite_index(const Triangle2& t) {
    return t.v[0] == kInf ? 0 : t.v[1] == kInf ? 1 : t.v[2] == kInf ? 2 : -1;
  }
  // Vertex ids are below kMaxTriangulationPoints < 2^31, kInf has the top bit set: one of
  // x, y, z is kInf when their OR has it.
  static bool any_infinite(std::uint32_t x, std::uint32_t y, std::uint32_t z) { return ((x | y | z) >> 31) != 0; }
  static bool has_infinite(const Triangle2& t) { return any_infinite(t.v[0], t.v[1], t.v[2]); }

  Location classify(std::uint32_t t, unsigned zero_mask) const {
    switch (zero_mask) {
      case 0: return {Where::kInside, t, 0};
      case 1: return {Where::kEdge, t, 0};
      case 2: return {Where::kEdge, t, 1};
      case 4: return {Where::kEdge, t, 2};
      case 3: return {Where::kVertex, t, 2};  // on the edges opposite 0 and 1: at v[2]
      case 5: return {Where::kVertex, t, 1};
      case 6: return {Where::kVertex, t, 0};
      default: throw std::logic_error("delaunay2d: a degenerate triangle");
    }
  }

  // Visibility walk from the last triangle: cross any edge p is strictly beyond. In a
  // Delaunay triangulation it cannot cycle (Edelsbrunner); bounded anyway, with a scan
  // of all triangles as the fallback.
  Location locate(const Point2& p) {
    const Triangle2* const tr = t_;
    const Point2* const xy = xy_;
    std::uint32_t t = last_;
    if (const int g = infinite_index(tr[t]); g >= 0) t = tr[t].adjacent[static_cast<std::size_t>(g)] / 3;
    std::uint32_t entry = 3;  // the index in t across which the walk came in (3: none)
    const std::size_t max_steps = std::size_t{count_} + 2;
    for (std::size_t step = 0; step < max_steps; ++step) {
      const Triangle2& T = tr[t];
      if (has_infinite(T)) return {Where::kOutside, t, 0};  // came in over its hull edge
      // The edges after the one the walk came in by (p is strictly inside that one), in
      // turn; from a random one at the start.
      std::uint32_t first = entry == 3 ? 0 : next3(entry);
      if (entry == 3) {
        rng_ = rng_ * 1664525u + 1013904223u;
        first = static_cast<std::uint32_t>((static_cast<std::uint64_t>(rng_) * 3) >> 32);
      }
      unsigned zero_mask = 0;
      bool moved = false;
      for (std::uint32_t s = 0, i = first; s < 3; ++s, i = next3(i)) {
        if (i == entry) continue;
        const int o = orient(xy[T.v[next3(i)]], xy[T.v[prev3(i)]], p, counts_);
        if (o < 0) {
          const std::uint32_t corner = T.adjacent[i];
          t = corner / 3;
          entry = corner % 3;
          moved = true;
          break;
        }
        if (o == 0) zero_mask |= 1u << i;
      }
      if (!moved) return classify(t, zero_mask);
    }
    return locate_by_scan(p);
  }

  [[gnu::noinline]] Location locate_by_scan(const Point2& p) {
    std::uint32_t outside = kInf;
    for (std::uint32_t t = 0; t < count_; ++t) {
      const Triangle2& T = t_[t];
      const int g = infinite_index(T);
      if (g >= 0) {
        const auto gi = static_cast<std::uint32_t>(g);
        if (outside == kInf && orient(xy_[T.v[next3(gi)]], xy_[T.v[prev3(gi)]], p, counts_) > 0) outside = t;
        continue;
      }
      unsigned zero_mask = 0;
      bool inside = true;
      for (std::uint32_t i = 0; i < 3 && inside; ++i) {
        const int o = orient(xy_[T.v[next3(i)]], xy_[T.v[prev3(i)]], p, counts_);
        if (o < 0) inside = false;
        if (o == 0) zero_mask |= 1u << i;
      }
      if (inside) return classify(t, zero_mask);
    }
    if (outside == kInf) throw std::logic_error("delaunay2d: a point in no triangle");
    return {Where::kOutside, outside, 0};
  }

  void insert(std::uint32_t p) {
    vof_[p] = p;
    const Location loc = locate(xy_[p]);
    switch (loc.where) {
      case Where::kVertex: {
        const std::uint32_t v = t_[loc.t].v[loc.k];
        vof_[p] = v;
        duplicates_.emplace_back(v, p);
        last_ = loc.t;
        return;
      }
      case Where::kInside:
      case Where::kOutside: split_triangle(loc.t, p); break;
      case Where::kEdge: split_edge(loc.t, loc.k, p); break;
    }
    ++vertices_;
    legalize();
  }

  // T = (v0, v1, v2) -> (p, v1, v2), (p, v2, v0), (p, v0, v1). Also for a ghost T
  // (p beyond its hull edge): the triangle on that edge and two ghosts.
  void split_triangle(std::uint32_t t, std::uint32_t p) {
    ensure(2);
    Triangle2* const tr = t_;
    const Triangle2 T = tr[t];
    const std::uint32_t b = take(), c = take();
    tr[t].v = {p, T.v[1], T.v[2]};
    tr[b].v = {p, T.v[2], T.v[0]};
    tr[c].v = {p, T.v[0], T.v[1]};
    link(t, 0, T.adjacent[0]), link(b, 0, T.adjacent[1]), link(c, 0, T.adjacent[2]);
    link(t, 1, b, 2), link(t, 2, c, 1), link(b, 1, c, 2);
    vt_[p] = t;
    set_vertex_triangle(T.v[0], b);
    last_ = t;
    push(t), push(b), push(c);
  }

  // p on the edge b -> c of T = (a, b, c) (a = v[k]), U = (q, c, b) beyond it (q may be
  // the infinite vertex): four triangles (p, a, b), (p, c, a), (p, q, c), (p, b, q).
  void split_edge(std::uint32_t t, std::uint32_t k, std::uint32_t p) {
    ensure(2);
    Triangle2* const tr = t_;
    const Triangle2 T = tr[t];
    const std::uint32_t a = T.v[k], b = T.v[next3(k)], c = T.v[prev3(k)];
    const std::uint32_t u = T.adjacent[k] / 3, j = T.adjacent[k] % 3;
    const Triangle2 U = tr[u];
    const std::uint32_t q = U.v[j];
    const std::uint32_t n_c = T.adjacent[prev3(k)], n_b = T.adjacent[next3(k)];
    const std::uint32_t m_c = U.adjacent[next3(j)], m_b = U.adjacent[prev3(j)];
    const std::uint32_t t2 = take(), u2 = take();
    tr[t].v = {p, a, b};
    tr[t2].v = {p, c, a};
    tr[u].v = {p, q, c};
    tr[u2].v = {p, b, q};
    link(t, 0, n_c), link(t2, 0, n_b), link(u, 0, m_b), link(u2, 0, m_c);
    link(t, 1, u2, 2), link(t, 2, t2, 1), link(t2, 2, u, 1), link(u, 2, u2, 1);
    vt_[p] = t;
    vt_[a] = t, vt_[b] = t, vt_[c] = u;
    set_vertex_triangle(q, u);
    last_ = t;
    push(t), push(t2), push(u), push(u2);
  }

  // Whether the edge x -> y of T = (p, x, y) must flip, q being the apex beyond it. A
  // ghost's "circumcircle" is the open half-plane beyond its hull edge: a ghost edge
  // flips when the hull would otherwise turn the wrong way at x or y.
  bool must_flip(std::uint32_t p, std::uint32_t x, std::uint32_t y, std::uint32_t q) {
    if (any_infinite(x, y, q)) [[unlikely]] return must_flip_ghost(p, x, y, q);
    return in_circle_test(xy_[p], xy_[x], xy_[y], xy_[q], counts_) > 0;
  }

  [[gnu::noinline]] bool must_flip_ghost(std::uint32_t p, std::uint32_t x, std::uint32_t y, std::uint32_t q) {
    if (q == kInf) return false;  // x -> y is a hull edge
    if (x == kInf) return orient(xy_[q], xy_[y], xy_[p], counts_) > 0;
    return orient(xy_[p], xy_[x], xy_[q], counts_) > 0;  // y == kInf
  }

  // Lawson flips around the new vertex p: every triangle on the stack has p at v[0].
  // The stack is last in, first out; after a flip the second of the two triangles it
  // leaves is tested at once (it would be popped next). Each flip raises p's degree by
  // one, so at most count_ flips (generous).
  void legalize() {
    std::size_t budget = std::size_t{count_} + 16;
    Triangle2* const tr = t_;  // no triangle is added here
    while (top_ > 0) {
      std::uint32_t t = stack_[--top_];
      for (;;) {
        Triangle2& T = tr[t];
        const std::uint32_t p = T.v[0], x = T.v[1], y = T.v[2];
        const std::uint32_t across = T.adjacent[0];
        const std::uint32_t u = across / 3, j = across % 3;
        Triangle2& U = tr[u];
        const std::uint32_t q = U.v[j];
        if (!must_flip(p, x, y, q)) break;
        if (budget-- == 0) throw std::logic_error("delaunay2d: flip bound exceeded");
        // (p, x, y) + (q, y, x) -> (p, x, q) + (p, q, y).
        const std::uint32_t c = U.adjacent[next3(j)], d = U.adjacent[prev3(j)];
        const std::uint32_t e = T.adjacent[1];
        T.v = {p, x, q};
        U.v = {p, q, y};
        link(t, 0, c), link(t, 1, u, 2), link(u, 0, d), link(u, 1, e);
        set_vertex_triangle(x, t);
        set_vertex_triangle(y, u);
        push(t);
        t = u;
      }
    }
  }

  // Each duplicate group's vertex goes to its highest input index (the last inserted).
  void resolve_duplicates() {
    std::vector<std::uint32_t>& vertex_of = out_.vertex_of;
    std::vector<Triangle2>& tri = out_.triangles;
    std::sort(duplicates_.begin(), duplicates_.end());
    for (std::size_t g = 0; g < duplicates_.size();) {
      const std::uint32_t v = duplicates_[g].first;
      std::size_t end = g;
      std::uint32_t holder = v;
      while (end < duplicates_.size() && duplicates_[end].first == v) holder = std::max(holder, duplicates_[end++].second);
      vertex_of[v] = holder;
      for (; g < end; ++g) vertex_of[duplicates_[g].second] = holder;
      if (holder == v) continue;
      for_each_incident(out_, v, [&](std::uint32_t t, int k) { tri[t].v[static_cast<std::size_t>(k)] = holder; });
      out_.vertex_triangle[holder] = out_.vertex_triangle[v];
    }
  }

  const Point2* xy_;
  std::size_t n_;
  Triangulation2& out_;
  Triangle2* t_ = nullptr;     // out_.triangles.data()
  std::uint32_t count_ = 0;    // triangles in use
  std::size_t size_ = 0;       // out_.triangles.size() (≥ count_)
  std::uint32_t* vt_ = nullptr;   // out_.vertex_triangle.data()
  std::uint32_t* vof_ = nullptr;  // out_.vertex_of.data()
  std::vector<std::uint32_t> stack_;  // stack_[0..top_)
  std::size_t top_ = 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> duplicates_;  // (vertex, point)
  std::uint32_t last_ = 0;
  std::uint32_t rng_ = 0x9E3779B9u;
  std::size_t vertices_ = 0;
  PredicateCounts counts_;
};

}  // namespace

std::size_t Triangulation2::finite_triangles() const {
  std::size_t count = 0;
  for (const Triangle2& t : triangles) count += is_ghost(t) ? 0 : 1;
  return count;
}

Triangulation2 triangulate(const Point2* xy, std::size_t n) {
  if (n > kMaxTriangulationPoints) throw std::length_error("delaunay2d: more than 7e8 points");
  Triangulation2 out;
  Builder(xy, n, out).run();
  return out;
}

int orientation(const Point2& a, const Point2& b, const Point2& c) {
  PredicateCounts counts;
  return orient(a, b, c, counts);
}

int in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  PredicateCounts counts;
  return in_circle_test(a, b, c, d, counts);
}

int orientation(const Point2& a, const Point2& b, const Point2& c, PredicateCounts& counts) { return orient(a, b, c, counts); }

int in_circle(const Point2& a, const Point2& b, const Point2& c, const Point2& d, PredicateCounts& counts) {
  return in_circle_test(a, b, c, d, counts);
}

}  // namespace aimpath::surface::detail
