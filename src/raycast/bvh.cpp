// The BVH: a binned SAH build of a binary tree (one thread, bvh_builder.cpp), collapsed
// into an 8-wide tree (bvh_collapse.cpp, node layout in bvh_node.hpp) whose leaves hold
// their triangles' vertices inline (bvh_leaves.cpp, layout in bvh_leaf.hpp); the queries
// are in bvh_traverse.cpp. This file: the triangles' boxes, the steps in order, the sizes.
#include "aimpath/raycast/bvh.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <string>

#include "aimpath/core/error.hpp"
#include "bvh_build.hpp"
#include "bvh_leaf.hpp"
#include "bvh_node.hpp"
#include "float_round.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {

using detail::kNone;
using detail::round_down;
using detail::round_up;

Bvh::Bvh(const TriangleMesh& mesh, BvhOptions options) {
  if (options.max_leaf_size < 1 || options.max_leaf_size > 255)
    throw InputError("BvhOptions.max_leaf_size: expected 1..255, found " +
                     std::to_string(options.max_leaf_size));
  if (options.sah_bins < 2 || options.sah_bins > 64)
    throw InputError("BvhOptions.sah_bins: expected 2..64, found " +
                     std::to_string(options.sah_bins));
  const std::size_t num_vertices = mesh.vertices.size();
  if (mesh.faces.size() >= kNone)
    throw InputError("mesh: " + std::to_string(mesh.faces.size()) +
                     " faces: at most 2^32 - 2 supported");

  DefaultInitVector<detail::PrimRef> refs;
  refs.reserve(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& face = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      if (face[k] >= num_vertices)
        throw InputError("mesh: face " + std::to_string(f) + ": vertex index " +
                         std::to_string(face[k]) + " >= " + std::to_string(num_vertices) +
                         " vertices");
    }
    const double* p[3] = {mesh.vertices[face[0]].data(), mesh.vertices[face[1]].data(),
                          mesh.vertices[face[2]].data()};
    if (!detail::triangle_usable(p[0], p[1], p[2])) continue;
    detail::PrimRef ref;
    for (int a = 0; a < 3; ++a) {
      ref.lo[a] = round_down(std::min({p[0][a], p[1][a], p[2][a]}));
      ref.hi[a] = round_up(std::max({p[0][a], p[1][a], p[2][a]}));
    }
    ref.lo[3] = 0.0f;
    ref.hi[3] = std::bit_cast<float>(static_cast<std::uint32_t>(f));
    refs.push_back(ref);
  }
  if (refs.empty()) {
    leaf_of_face_.assign(mesh.faces.size(), kNone);
    return;
  }

  {
    DefaultInitVector<detail::BinNode> bin_nodes;
    detail::build_binary_tree(refs, bin_nodes, options.max_leaf_size, options.sah_bins);
    depth_ = detail::collapse(bin_nodes, &nodes_);
  }
  detail::pack_leaves(mesh, refs, nodes_, leaf_data_, face_ids_, leaf_of_face_);
}

Bvh::~Bvh() = default;
Bvh::Bvh(const Bvh&) = default;
Bvh::Bvh(Bvh&&) noexcept = default;
Bvh& Bvh::operator=(const Bvh&) = default;
Bvh& Bvh::operator=(Bvh&&) noexcept = default;

std::size_t Bvh::num_triangles() const { return face_ids_.size(); }

std::size_t Bvh::num_nodes() const { return nodes_.size(); }

std::size_t Bvh::memory_bytes() const {
  return allocated_bytes(nodes_) + allocated_bytes(leaf_data_) +
         allocated_bytes(face_ids_) + allocated_bytes(leaf_of_face_);
}

std::span<const std::uint32_t> BvhInternals::leaf_faces(const Bvh& bvh, const Node& node, int c) {
  const detail::LeafView leaf(bvh.leaf_data_.data(), node.child[c]);
  return {bvh.face_ids_.data() + leaf.first_slot, leaf.count};
}

}  // namespace aimpath::raycast
