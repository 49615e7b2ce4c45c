// Bvh::visit_nearest: a best-first walk of the boxes by their distance from a point.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "bvh_node.hpp"

namespace aimpath::raycast {
namespace {

// Distance from p to the box of child c of node (0 inside it).
double box_distance(const BvhNode& node, int c, const Vec3& p) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double lo = node.bounds[k][c], hi = node.bounds[k + 3][c];
    const double e = p[k] < lo ? lo - p[k] : (p[k] > hi ? p[k] - hi : 0.0);
    d2 += e * e;
  }
  return std::sqrt(d2);
}

}  // namespace

void Bvh::visit_nearest(const Vec3& p, double slack, double best,
                        const std::function<double(std::uint32_t face)>& visit) const {
  if (nodes_.empty()) return;
  std::vector<std::pair<double, std::size_t>> heap = {{0.0, 0}};  // (lower bound, node)
  const auto greater = [](const auto& a, const auto& b) { return a.first > b.first; };
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), greater);
    const auto [bound, index] = heap.back();
    heap.pop_back();
    if (bound >= best) break;
    const Node& node = nodes_[index];
    for (int c = 0; c < kBvhWidth; ++c) {
      if (node.child[c] == kEmptyChild) continue;
      const double lower = box_distance(node, c, p) - slack;
      if (lower >= best) continue;
      if (node.count[c] > 0) {
        for (const std::uint32_t f : BvhInternals::leaf_faces(*this, node, c)) best = visit(f);
      } else {
        heap.emplace_back(lower, BvhInternals::inner_child(node, c));
        std::push_heap(heap.begin(), heap.end(), greater);
      }
    }
  }
}

}  // namespace aimpath::raycast
