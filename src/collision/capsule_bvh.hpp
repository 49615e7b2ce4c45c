// The scanned surface for the collision check: a binary tree of axis-aligned boxes over its
// triangles, and the exact distance from a capsule (a segment and a radius; a sphere is a
// zero-length segment) to the nearest triangle. FCL 0.7's mesh–shape distance takes ~30 ms
// on a 1M-triangle scan (its build ~4 s), this ~10 µs (docs/performance.md). Private to the
// collision stage.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::collision::detail {

class CapsuleBvh {
 public:
  /// Builds over mesh.faces (copied); throws InputError when a face index is out of range or
  /// there is no face.
  explicit CapsuleBvh(const TriangleMesh& mesh);

  /// The distance from the capsule (segment a–b grown by radius) to the nearest triangle,
  /// at least 0, at most cap: the search stops there and returns cap exactly.
  double distance(const Vec3& a, const Vec3& b, double radius, double cap = 1e300) const;

  /// A slab {x : |u·x − centre| <= half} (u a unit vector) that holds the shape.
  struct Slab {
    Vec3 u = Vec3::UnitZ();
    double centre = 0.0, half = 0.0;
  };
  /// The exact distance of a convex shape that lies in the capsule and in every slab to the
  /// nearest triangle, at least 0, at most cap (returned exactly when nothing is nearer).
  /// The larger of the capsule's and the slabs' distances to a box or a triangle is the
  /// lower bound that prunes; `exact` (the shape's distance to one triangle) is asked only
  /// of the triangles whose bound is below the nearest found so far.
  using TriangleDistance = std::function<double(const Vec3&, const Vec3&, const Vec3&)>;
  double distance(const Vec3& a, const Vec3& b, double radius, double cap, std::span<const Slab> slabs,
                  const TriangleDistance& exact) const;

  std::size_t triangles() const { return tri_.size() / 3; }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::uint32_t first = 0, count = 0;  // leaf: triangles [first, first + count); inner: count 0
    std::uint32_t left = 0, right = 0;    // children of an inner node
  };
  std::vector<Node> nodes_;
  std::vector<Vec3> tri_;  // 3 vertices per triangle, in leaf order
  std::uint32_t build(std::vector<std::uint32_t>& order, std::vector<Vec3>& centroid, std::uint32_t begin,
                      std::uint32_t end, const TriangleMesh& mesh, int depth);
};

/// Squared distance between segments p1–q1 and p2–q2 (Ericson, Real-Time Collision
/// Detection, 5.1.9).
double segment_segment_sq(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2);
/// Distance between segment p–q and triangle abc (0 when they cross).
double segment_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace aimpath::collision::detail
