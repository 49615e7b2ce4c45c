// CGAL's side: AABB_tree over the seabed triangles with first_intersection
// (Epick kernel), and Delaunay_triangulation_2 with Projection_traits_xy_3 used directly on
// the unorganized seabed points (no edge filter: it covers the convex hull). JSON lines.
//   peers_cgal [--max-exp 6] [--tasks raycast,mesh] [--repeats 2] [--rays-side 1000]
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Projection_traits_xy_3.h>

#include <optional>

#include "tasks.hpp"

namespace {

using namespace aimpath;
using namespace aimpath::bench;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangles = std::vector<K::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

K::Point_3 point(const Vec3& p) { return {p.x(), p.y(), p.z()}; }

// CGAL's tree is slow next to the others: every 4th ray of each set (the throughput compares).
constexpr std::size_t kRayStride = 4;

void raycast_task(const Options& o) {
  const std::vector<RaySet> sets = ray_sets(o.rays_side);
  for (const double size : o.sizes()) {
    const TriangleMesh mesh = seabed(seabed_side(size));
    const double tris = static_cast<double>(mesh.faces.size());
    run_isolated("cgal aabb " + std::to_string(mesh.faces.size()), [&] {
      std::vector<Record> out;
      Triangles triangles;
      triangles.reserve(mesh.faces.size());
      for (const Face& f : mesh.faces)
        triangles.emplace_back(point(mesh.vertices[f[0]]), point(mesh.vertices[f[1]]), point(mesh.vertices[f[2]]));
      std::optional<Tree> tree;
      const Timing build = best_of(o.repeats, [&] {
        tree.emplace(triangles.begin(), triangles.end());
        tree->build();
      });
      Record b{"build", "cgal", tris};
      b.timed(build, tris).num("triangles", tris);
      b.peak_mb = peak_so_far_mb();
      out.push_back(b);
      for (const RaySet& set : sets) {
        const std::vector<raycast::Ray> rays = strided(set.rays, kRayStride);
        std::size_t hits = 0;
        const Timing t = best_of(1, [&] {
          hits = 0;
          for (const raycast::Ray& ray : rays)
            hits += tree->first_intersection(K::Ray_3(point(ray.origin), K::Vector_3(ray.direction.x(), ray.direction.y(),
                                                                                        ray.direction.z())))
                        .has_value();
        });
        Record r{set.task, "cgal", tris};
        r.timed(t, static_cast<double>(rays.size())).num("rays", static_cast<double>(rays.size())).num("hits", static_cast<double>(hits));
        out.push_back(r);
      }
      return out;
    });
  }
}

void mesh_task(const Options& o) {
  using Delaunay = CGAL::Delaunay_triangulation_2<CGAL::Projection_traits_xy_3<K>>;
  for (const double size : o.sizes()) {
    const PointCloud cloud = unorganized(static_cast<std::size_t>(size));
    run_isolated("cgal delaunay " + std::to_string(cloud.size()), [&] {
      std::vector<K::Point_3> points;
      points.reserve(cloud.size());
      for (const Vec3& p : cloud.points) points.push_back(point(p));
      std::optional<Delaunay> dt;
      const Timing t = best_of(o.repeats, [&] {
        dt.emplace();
        dt->insert(points.begin(), points.end());
      });
      std::vector<std::array<Vec3, 3>> faces;
      for (auto f = dt->finite_faces_begin(); f != dt->finite_faces_end(); ++f) {
        std::array<Vec3, 3> tri;
        for (int k = 0; k < 3; ++k) {
          const K::Point_3& p = f->vertex(k)->point();
          tri[static_cast<std::size_t>(k)] = Vec3(p.x(), p.y(), p.z());
        }
        faces.push_back(tri);
      }
      Record r{"mesh_unorganized", "cgal", static_cast<double>(cloud.size())};
      r.timed(t, static_cast<double>(cloud.size()));
      coverage(r, cloud.size(), faces.size(), total_area(faces.size(), [&](std::size_t i) { return faces[i]; }));
      return std::vector<Record>{r};
    });
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  if (o.has("raycast")) raycast_task(o);
  if (o.has("mesh")) mesh_task(o);
  return 0;
}
