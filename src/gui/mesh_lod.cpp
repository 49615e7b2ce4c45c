#include "aimpath/gui/mesh_lod.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace aimpath::gui {

TriangleMesh display_lod(const TriangleMesh& mesh, std::size_t max_faces) {
  if (mesh.num_faces() <= max_faces || mesh.vertices.empty()) {
    TriangleMesh copy;
    copy.vertices = mesh.vertices;
    copy.faces = mesh.faces;
    return copy;
  }
  Eigen::AlignedBox3d box;
  for (const Vec3& v : mesh.vertices) box.extend(v);
  const Vec3 size = box.sizes();
  // A sheet's area is about that of its two largest extents; aim at max_faces / 2 cells.
  double extents[3] = {size.x(), size.y(), size.z()};
  std::sort(extents, extents + 3);
  const double area = std::max(extents[1] * extents[2], 1e-12);
  double cell = std::sqrt(area / std::max<double>(1.0, 0.5 * static_cast<double>(max_faces)));
  for (;;) {
    std::unordered_map<std::uint64_t, std::uint32_t> cell_of;
    cell_of.reserve(mesh.vertices.size());
    std::vector<std::uint32_t> remap(mesh.vertices.size());
    std::vector<Vec3> sum;
    std::vector<int> count;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Vec3 q = (mesh.vertices[i] - box.min()) / cell;
      const auto ix = static_cast<std::uint64_t>(q.x()), iy = static_cast<std::uint64_t>(q.y()),
                 iz = static_cast<std::uint64_t>(q.z());
      const std::uint64_t key = (ix << 42) ^ (iy << 21) ^ iz;
      const auto [it, fresh] = cell_of.emplace(key, static_cast<std::uint32_t>(sum.size()));
      if (fresh) {
        sum.push_back(Vec3::Zero());
        count.push_back(0);
      }
      remap[i] = it->second;
      sum[it->second] += mesh.vertices[i];
      ++count[it->second];
    }
    TriangleMesh lod;
    for (const Face& f : mesh.faces) {
      const Face g{remap[f[0]], remap[f[1]], remap[f[2]]};
      if (g[0] != g[1] && g[1] != g[2] && g[0] != g[2]) lod.faces.push_back(g);
    }
    if (lod.faces.size() <= max_faces) {
      lod.vertices.resize(sum.size());
      for (std::size_t c = 0; c < sum.size(); ++c) lod.vertices[c] = sum[c] / count[c];
      return lod;
    }
    cell *= 1.25;
  }
}

}  // namespace aimpath::gui
