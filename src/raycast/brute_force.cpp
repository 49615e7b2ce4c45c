// The paper's linear scan (§4–5): every triangle tried, the previous hit first.
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/raycast/bvh.hpp"
#include "watertight.hpp"

namespace aimpath::raycast {

std::optional<Hit> first_hit_brute_force(const TriangleMesh& mesh, const Ray& ray,
                                         std::uint32_t* hint) {
  const std::size_t num_vertices = mesh.vertices.size();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.faces[f][k] >= num_vertices)
        throw InputError("mesh: face " + std::to_string(f) + ": vertex index " +
                         std::to_string(mesh.faces[f][k]) + " >= " +
                         std::to_string(num_vertices) + " vertices");
    }
  }
  detail::PreparedRay r;
  if (!detail::prepare_ray(ray, &r)) return std::nullopt;
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  double best_t = r.t_max;
  std::uint32_t best_id = kNone;
  detail::Candidate best{};
  auto test = [&](std::uint32_t f) {
    const Face& face = mesh.faces[f];
    const double* p0 = mesh.vertices[face[0]].data();
    const double* p1 = mesh.vertices[face[1]].data();
    const double* p2 = mesh.vertices[face[2]].data();
    detail::Candidate c;
    if (detail::triangle_usable(p0, p1, p2) && detail::intersect(r, p0, p1, p2, best_t, &c) &&
        detail::nearer(c.t, f, best_t, best_id)) {
      best = c;
      best_t = c.t;
      best_id = f;
    }
  };
  if (hint != nullptr && *hint < mesh.faces.size()) test(*hint);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) test(static_cast<std::uint32_t>(f));
  if (best_id == kNone) return std::nullopt;
  if (hint != nullptr) *hint = best_id;
  return detail::make_hit(ray, r, best, best_id);
}

}  // namespace aimpath::raycast
