// Refitting a built BVH to moved vertices: each leaf's vertices rewritten from the mesh,
// then every box from the leaves up (the nodes are depth-first, so in reverse order a
// node's children come before it).
#include <algorithm>
#include <cstring>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "bvh_leaf.hpp"
#include "bvh_node.hpp"
#include "float_round.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {

void Bvh::refit(const TriangleMesh& mesh) {
  if (mesh.faces.size() != leaf_of_face_.size())
    throw InputError("Bvh::refit: " + std::to_string(mesh.faces.size()) + " faces for a tree built over " +
                     std::to_string(leaf_of_face_.size()));
  for (const std::uint32_t f : face_ids_) {
    for (const std::uint32_t v : mesh.faces[f]) {
      if (v >= mesh.vertices.size() || !(mesh.vertices[v].cwiseAbs().maxCoeff() <= detail::kMaxCoordinate))
        throw InputError("Bvh::refit: face " + std::to_string(f) + ": vertex " + std::to_string(v) +
                         " out of range or not finite");
    }
  }
  for (std::size_t i = nodes_.size(); i-- > 0;) {
    Node& node = nodes_[i];
    for (int c = 0; c < kBvhWidth; ++c) {
      if (node.child[c] == kEmptyChild) continue;
      float lo[3], hi[3];
      if (node.count[c] > 0) {
        // the leaf's vertices (shared corners are written once per corner, with the same value)
        const detail::LeafView leaf(leaf_data_.data(), node.child[c]);
        double* vertices = leaf_data_.data() + node.child[c] + detail::leaf_header_words(leaf.count);
        double box_lo[3] = {detail::kInf, detail::kInf, detail::kInf};
        double box_hi[3] = {-detail::kInf, -detail::kInf, -detail::kInf};
        for (std::uint32_t k = 0; k < leaf.count; ++k) {
          const Face& face = mesh.faces[face_ids_[leaf.first_slot + k]];
          for (int j = 0; j < 3; ++j) {
            double* corner = vertices + (leaf.corner(k, j) - leaf.vertices);
            const Vec3& p = mesh.vertices[face[j]];
            for (int a = 0; a < 3; ++a) {
              corner[a] = p[a];
              box_lo[a] = std::min(box_lo[a], p[a]);
              box_hi[a] = std::max(box_hi[a], p[a]);
            }
          }
        }
        for (int a = 0; a < 3; ++a) {
          lo[a] = detail::round_down(box_lo[a]);
          hi[a] = detail::round_up(box_hi[a]);
        }
      } else {
        const Node& child = nodes_[node.child[c] / sizeof(Node)];
        for (int a = 0; a < 3; ++a) {
          lo[a] = *std::min_element(child.bounds[a], child.bounds[a] + kBvhWidth);
          hi[a] = *std::max_element(child.bounds[3 + a], child.bounds[3 + a] + kBvhWidth);
        }
      }
      for (int a = 0; a < 3; ++a) {
        node.bounds[a][c] = lo[a];
        node.bounds[3 + a][c] = hi[a];
      }
    }
  }
}

}  // namespace aimpath::raycast
