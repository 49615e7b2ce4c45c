#include "capsule_bvh.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "aimpath/core/error.hpp"
#include "aimpath/core/geometry.hpp"

namespace aimpath::collision::detail {
namespace {

constexpr std::uint32_t kLeafSize = 4;
constexpr int kMaxDepth = 64;
constexpr double kPiece = 0.02;  // m: a segment's pieces for the boxes' lower bound
constexpr int kMaxPieces = 32;

}  // namespace

double segment_segment_sq(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  constexpr double kEps = 1e-18;
  if (a <= kEps && e <= kEps) return r.squaredNorm();
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > kEps * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p1 + d1 * s - (p2 + d2 * t)).squaredNorm();
}

double segment_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Crossing: the segment's ends on opposite sides of the plane (or on it) and the crossing
  // point inside the triangle.
  const Vec3 n = (b - a).cross(c - a);
  const double sp = n.dot(p - a), sq = n.dot(q - a);
  if (sp * sq <= 0.0 && sp != sq) {
    const Vec3 x = p + (q - p) * (sp / (sp - sq));
    const double u = n.dot((b - a).cross(x - a)), v = n.dot((c - b).cross(x - b)), w = n.dot((a - c).cross(x - c));
    if (u >= 0.0 && v >= 0.0 && w >= 0.0) return 0.0;
  }
  double best = std::min((p - closest_point_on_triangle(p, a, b, c)).squaredNorm(),
                         (q - closest_point_on_triangle(q, a, b, c)).squaredNorm());
  if ((q - p).squaredNorm() > 0.0) {
    best = std::min(best, segment_segment_sq(p, q, a, b));
    best = std::min(best, segment_segment_sq(p, q, b, c));
    best = std::min(best, segment_segment_sq(p, q, c, a));
  }
  return std::sqrt(best);
}

CapsuleBvh::CapsuleBvh(const TriangleMesh& mesh) {
  if (mesh.faces.empty()) throw InputError("surface: the mesh has no faces");
  for (const Face& f : mesh.faces)
    if (f[0] >= mesh.vertices.size() || f[1] >= mesh.vertices.size() || f[2] >= mesh.vertices.size())
      throw InputError("surface: a face index is out of range");
  const auto n = static_cast<std::uint32_t>(mesh.faces.size());
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::vector<Vec3> centroid(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Face& f = mesh.faces[i];
    centroid[i] = (mesh.vertices[f[0]] + mesh.vertices[f[1]] + mesh.vertices[f[2]]) / 3.0;
  }
  nodes_.reserve(2 * n / kLeafSize + 1);
  tri_.reserve(3 * static_cast<std::size_t>(n));
  build(order, centroid, 0, n, mesh, 0);
}

std::uint32_t CapsuleBvh::build(std::vector<std::uint32_t>& order, std::vector<Vec3>& centroid, std::uint32_t begin,
                                std::uint32_t end, const TriangleMesh& mesh, int depth) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, cbox;
  for (std::uint32_t i = begin; i < end; ++i) {
    const Face& f = mesh.faces[order[i]];
    for (int k = 0; k < 3; ++k) box.extend(mesh.vertices[f[k]]);
    cbox.extend(centroid[order[i]]);
  }
  nodes_[index].box = box;
  if (end - begin <= kLeafSize || depth >= kMaxDepth || cbox.sizes().maxCoeff() <= 0.0) {
    nodes_[index].first = static_cast<std::uint32_t>(tri_.size() / 3);
    nodes_[index].count = end - begin;
    for (std::uint32_t i = begin; i < end; ++i) {
      const Face& f = mesh.faces[order[i]];
      for (int k = 0; k < 3; ++k) tri_.push_back(mesh.vertices[f[k]]);
    }
    return index;
  }
  int axis = 0;
  cbox.sizes().maxCoeff(&axis);
  const std::uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                   [&](std::uint32_t x, std::uint32_t y) { return centroid[x][axis] < centroid[y][axis]; });
  const std::uint32_t left = build(order, centroid, begin, mid, mesh, depth + 1);
  const std::uint32_t right = build(order, centroid, mid, end, mesh, depth + 1);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

double CapsuleBvh::distance(const Vec3& a, const Vec3& b, double radius, double cap) const {
  return distance(a, b, radius, cap, {}, TriangleDistance());
}

double CapsuleBvh::distance(const Vec3& a, const Vec3& b, double radius, double cap, std::span<const Slab> slabs,
                            const TriangleDistance& exact) const {
  // The segment lies in the union of the boxes of its pieces (at most kPiece long, at most
  // kMaxPieces): a box's distance to it is at least the smallest gap to one of them.
  const double length = (b - a).norm();
  const int pieces = std::clamp(static_cast<int>(std::ceil(length / kPiece)), 1, kMaxPieces);
  Vec3 lo[kMaxPieces], hi[kMaxPieces];
  for (int i = 0; i < pieces; ++i) {
    const Vec3 p = a + (b - a) * (static_cast<double>(i) / pieces), q = a + (b - a) * (static_cast<double>(i + 1) / pieces);
    lo[i] = p.cwiseMin(q);
    hi[i] = p.cwiseMax(q);
  }
  // Lower bounds on the capsule's distance (the segment's less the radius, at least 0).
  const auto lower = [&](const Eigen::AlignedBox3d& box) {
    double best_sq = 1e300;
    for (int i = 0; i < pieces; ++i)
      best_sq = std::min(best_sq, (lo[i] - box.max()).cwiseMax(box.min() - hi[i]).cwiseMax(0.0).squaredNorm());
    double lb = std::max(0.0, std::sqrt(best_sq) - radius);
    for (const Slab& slab : slabs) {
      const double mid = slab.u.dot(box.center()), reach = slab.u.cwiseAbs().dot(0.5 * box.sizes());
      lb = std::max(lb, std::max(mid - reach - (slab.centre + slab.half), (slab.centre - slab.half) - (mid + reach)));
    }
    return lb;
  };
  const auto slab_gap = [&](const Vec3& p, const Vec3& q, const Vec3& r) {
    double gap = 0.0;
    for (const Slab& slab : slabs) {
      const double x = slab.u.dot(p), y = slab.u.dot(q), z = slab.u.dot(r);
      gap = std::max(gap, std::max(std::min({x, y, z}) - (slab.centre + slab.half),
                                   (slab.centre - slab.half) - std::max({x, y, z})));
    }
    return gap;
  };
  double best = cap;
  std::uint32_t stack[2 * kMaxDepth + 2];
  double stack_lb[2 * kMaxDepth + 2];
  int top = 0;
  stack[top] = 0;
  stack_lb[top++] = lower(nodes_[0].box);
  while (top > 0) {
    --top;
    if (stack_lb[top] >= best) continue;
    const Node& node = nodes_[stack[top]];
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const Vec3 &p = tri_[3 * i], &q = tri_[3 * i + 1], &r = tri_[3 * i + 2];
        const double d = std::max({0.0, segment_triangle(a, b, p, q, r) - radius, slab_gap(p, q, r)});
        if (d >= best) continue;
        best = exact ? std::min(best, std::max(d, exact(p, q, r))) : d;
      }
      continue;
    }
    const double l = lower(nodes_[node.left].box), r = lower(nodes_[node.right].box);
    // The nearer child last, so it is popped first.
    if (l < r) {
      if (r < best) { stack[top] = node.right; stack_lb[top++] = r; }
      if (l < best) { stack[top] = node.left; stack_lb[top++] = l; }
    } else {
      if (l < best) { stack[top] = node.left; stack_lb[top++] = l; }
      if (r < best) { stack[top] = node.right; stack_lb[top++] = r; }
    }
  }
  return best;  // cap exactly when nothing is nearer: callers compare it with the margin
}

}  // namespace aimpath::collision::detail
