// The 8-wide tree of the BVH, collapsed from the binary one.
#include <algorithm>
#include <cstdint>
#include <string>

#include "aimpath/core/error.hpp"
#include "bvh_build.hpp"

namespace aimpath::raycast::detail {
namespace {

// Collapses the binary tree into the 8-wide one: each wide node takes the two children
// of a binary inner node, then opens its largest inner child (by surface area) until it
// has eight; inner children are written as byte offsets from the root (BvhNode::child).
// Returns the depth of the deepest wide leaf (root = 0). Throws InputError beyond the
// 2^24 nodes that 32-bit offsets reach.
class Collapser {
 public:
  Collapser(const DefaultInitVector<BinNode>& bin, DefaultInitVector<BvhNode>* wide)
      : bin_(bin), wide_(*wide) {}

  int run() {
    // Leaves under each binary node (children come after their parent).
    leaves_.resize(bin_.size());
    for (std::size_t i = bin_.size(); i-- > 0;)
      leaves_[i] = bin_[i].count > 0 ? 1u : leaves_[i + 1] + leaves_[bin_[i].first_or_right];
    wide_.clear();
    wide_.reserve(bin_.size() / 6 + 2);
    if (bin_[0].count > 0) {  // a leaf root: one wide node with one child
      const std::uint32_t only[1] = {0};
      emit(only, 1, 0);
    } else {
      const std::uint32_t two[2] = {1, bin_[0].first_or_right};
      emit(two, 2, 0);
    }
    return max_depth_;
  }

 private:
  static float half_area(const BinNode& n) {
    const float dx = n.bounds[3] - n.bounds[0], dy = n.bounds[4] - n.bounds[1],
                dz = n.bounds[5] - n.bounds[2];
    return dx * dy + dy * dz + dz * dx;
  }

  // Appends the wide node with the given binary children (opened further here).
  std::uint32_t emit(const std::uint32_t* first, int n, int depth) {
    std::uint32_t children[kBvhWidth];
    std::copy(first, first + n, children);
    while (n < kBvhWidth) {
      int best = -1;
      float best_area = -1.0f;
      for (int k = 0; k < n; ++k) {
        const BinNode& b = bin_[children[k]];
        if (b.count != 0) continue;
        // A subtree that fits in the slots left is opened first (whole: no node of a
        // few children below), else the largest box.
        const float score = leaves_[children[k]] <= static_cast<std::uint32_t>(kBvhWidth - n + 1)
                                ? kInf - static_cast<float>(leaves_[children[k]])
                                : half_area(b);
        if (score > best_area) {
          best_area = score;
          best = k;
        }
      }
      if (best < 0) break;
      const std::uint32_t opened = children[best];
      children[best] = opened + 1;
      children[n++] = bin_[opened].first_or_right;
    }
    constexpr std::size_t kMaxNodes = (std::size_t{1} << 32) / sizeof(BvhNode);
    if (wide_.size() >= kMaxNodes)
      throw InputError("mesh: too large for the BVH's 32-bit node offsets (more than " +
                       std::to_string(kMaxNodes) + " nodes)");
    const std::uint32_t index = static_cast<std::uint32_t>(wide_.size());
    wide_.emplace_back();
    {
      BvhNode& w = wide_[index];
      for (int c = 0; c < kBvhWidth; ++c) {
        for (int a = 0; a < 3; ++a) {
          w.bounds[a][c] = kInf;
          w.bounds[3 + a][c] = -kInf;
        }
        w.child[c] = kEmptyChild;
        w.count[c] = 0;
      }
      for (std::uint32_t& p : w.pad) p = 0;
      for (int c = 0; c < n; ++c) {
        const BinNode& b = bin_[children[c]];
        for (int k = 0; k < 6; ++k) w.bounds[k][c] = b.bounds[k];
        if (b.count > 0) {
          w.child[c] = b.first_or_right;
          w.count[c] = static_cast<std::uint8_t>(b.count);
          max_depth_ = std::max(max_depth_, depth + 1);
        }
      }
    }
    for (int c = 0; c < n; ++c) {
      const BinNode& b = bin_[children[c]];
      if (b.count > 0) continue;
      const std::uint32_t two[2] = {children[c] + 1, b.first_or_right};
      const std::uint32_t child = emit(two, 2, depth + 1);
      // wide_ may have grown: index, not a reference
      wide_[index].child[c] = child * static_cast<std::uint32_t>(sizeof(BvhNode));
    }
    return index;
  }

  const DefaultInitVector<BinNode>& bin_;
  DefaultInitVector<BvhNode>& wide_;
  DefaultInitVector<std::uint32_t> leaves_;
  int max_depth_ = 0;
};

}  // namespace

int collapse(const DefaultInitVector<BinNode>& bin, DefaultInitVector<BvhNode>* wide) {
  const int depth = Collapser(bin, wide).run();
  if (wide->capacity() - wide->size() > wide->size() / 8) wide->shrink_to_fit();
  return depth;
}

}  // namespace aimpath::raycast::detail
