// aimpath's side of the side-by-side runs: BVH and vertical-grid ray casting,
// the batch API on 2 threads, the paper's linear scan with the previous-triangle hint
// (small sizes), 2.5D Delaunay meshing and the plane fit. JSON lines on stdout.
//   peers_aimpath [--max-exp 6] [--tasks raycast,mesh,plane] [--repeats 2] [--rays-side 1000]
#include <optional>

#include "aimpath/raycast/bvh.hpp"
#include "aimpath/raycast/vertical_grid.hpp"
#include "aimpath/surface/delaunay_mesher.hpp"
#include "aimpath/surface/plane_fit.hpp"
#include "tasks.hpp"

namespace {

using namespace aimpath;
using namespace aimpath::bench;
using raycast::Bvh;
using raycast::Hit;
using raycast::Ray;

std::size_t count_single(const Bvh& bvh, const std::vector<Ray>& rays, bool hint) {
  std::size_t hits = 0;
  std::uint32_t h = 0;
  for (const Ray& ray : rays) hits += bvh.first_hit(ray, hint ? &h : nullptr).has_value();
  return hits;
}

void raycast_task(const Options& o) {
  const std::vector<RaySet> sets = ray_sets(o.rays_side);
  for (const double size : o.sizes()) {
    const TriangleMesh mesh = seabed(seabed_side(size));
    const double tris = static_cast<double>(mesh.faces.size());
    const double mesh_mb = (mesh.vertices.size() * sizeof(Vec3) + mesh.faces.size() * sizeof(Face)) / 1e6;
    run_isolated("aimpath bvh " + std::to_string(mesh.faces.size()), [&] {
      std::vector<Record> out;
      std::optional<Bvh> bvh;
      const Timing build = best_of(o.repeats, [&] { bvh.emplace(mesh); });
      Record b{"build", "aimpath", tris};
      b.timed(build, tris).num("triangles", tris).num("bvh_mb", bvh->memory_bytes() / 1e6)
          .num("mesh_bvh_mb", bvh->memory_bytes() / 1e6 + mesh_mb).num("nodes", static_cast<double>(bvh->num_nodes()));
      b.peak_mb = peak_so_far_mb();
      out.push_back(b);
      for (const RaySet& set : sets) {
        const double n = static_cast<double>(set.rays.size());
        for (const bool hint : {false, true}) {
          std::size_t hits = 0;
          const Timing t = best_of(o.repeats, [&] { hits = count_single(*bvh, set.rays, hint); });
          Record r{set.task, hint ? "aimpath-hint" : "aimpath", tris};
          r.timed(t, n).num("rays", n).num("hits", static_cast<double>(hits));
          out.push_back(r);
        }
        std::vector<std::optional<Hit>> hits(set.rays.size());
        for (const int threads : {1, 2}) {
          const Timing t = best_of(o.repeats, [&] { bvh->first_hits(set.rays, hits, threads); });
          Record r{set.task, threads == 1 ? "aimpath-batch" : "aimpath-2t", tris};
          r.threads = threads;
          r.timed(t, n).num("rays", n);
          out.push_back(r);
        }
      }
      return out;
    });
    run_isolated("aimpath grid " + std::to_string(mesh.faces.size()), [&] {
      std::vector<Record> out;
      std::optional<raycast::VerticalGrid> grid;
      const Timing build = best_of(o.repeats, [&] { grid.emplace(mesh); });
      Record b{"build", "aimpath-grid", tris};
      b.timed(build, tris).num("triangles", tris).num("grid_mb", grid->memory_bytes() / 1e6)
          .num("mesh_grid_mb", grid->memory_bytes() / 1e6 + mesh_mb);
      b.peak_mb = peak_so_far_mb();
      out.push_back(b);
      const std::vector<Ray>& rays = sets[1].rays;  // vertical raster only
      std::size_t hits = 0;
      const Timing t = best_of(o.repeats, [&] {
        hits = 0;
        for (const Ray& ray : rays) hits += grid->first_hit(ray).has_value();
      });
      Record r{sets[1].task, "aimpath-grid", tris};
      r.timed(t, static_cast<double>(rays.size())).num("rays", static_cast<double>(rays.size())).num("hits", static_cast<double>(hits));
      out.push_back(r);
      return out;
    });
    // The paper's linear scan (+ hint): ~2·10^7 ray–triangle tests per ray set, sizes <= 10^5.
    if (size <= 1e5) {
      run_isolated("linear scan " + std::to_string(mesh.faces.size()), [&] {
        std::vector<Record> out;
        const std::size_t count = std::max<std::size_t>(20, static_cast<std::size_t>(2e7 / tris));
        for (const RaySet& set : sets) {
          const std::vector<Ray> few = strided(set.rays, std::max<std::size_t>(1, set.rays.size() / count));
          std::size_t hits = 0;
          const Timing t = best_of(1, [&] {
            std::uint32_t hint = 0;
            hits = 0;
            for (const Ray& ray : few) hits += raycast::first_hit_brute_force(mesh, ray, &hint).has_value();
          });
          Record r{set.task, "linear-scan", tris};
          r.timed(t, static_cast<double>(few.size())).num("rays", static_cast<double>(few.size())).num("hits", static_cast<double>(hits));
          out.push_back(r);
        }
        return out;
      });
    }
  }
}

void mesh_task(const Options& o) {
  for (const double size : o.sizes()) {
    const PointCloud cloud = unorganized(static_cast<std::size_t>(size));
    run_isolated("aimpath delaunay " + std::to_string(cloud.size()), [&] {
      std::optional<surface::MeshResult> result;
      const Timing t = best_of(o.repeats, [&] { result = surface::mesh_delaunay(cloud); });
      const TriangleMesh& m = result->mesh;
      Record r{"mesh_unorganized", "aimpath", static_cast<double>(cloud.size())};
      r.timed(t, static_cast<double>(cloud.size()));
      coverage(r, cloud.size(), m.faces.size(), total_area(m.faces.size(), [&](std::size_t i) {
                 const Face& f = m.faces[i];
                 return std::array<Vec3, 3>{m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]};
               }));
      return std::vector<Record>{r};
    });
  }
}

void plane_task(const Options& o) {
  for (int e = 3; e <= std::min(o.max_exp + 1, 7); ++e) {
    const PointCloud cloud = bottom(static_cast<std::size_t>(std::pow(10.0, e)), false);
    run_isolated("aimpath plane " + std::to_string(cloud.size()), [&] {
      std::vector<Record> out;
      for (const bool fixed : {false, true}) {
        surface::PlaneFitOptions options;
        if (fixed) options.inlier_threshold = 0.015;  // 3 sigma, as given to the peers
        std::optional<surface::PlaneFit> fit;
        const Timing t = best_of(o.repeats, [&] { fit = surface::fit_plane(cloud, options); });
        Record r{"plane_fit", fixed ? "aimpath-fixed" : "aimpath", static_cast<double>(cloud.size())};
        r.timed(t, static_cast<double>(cloud.size())).num("inliers", static_cast<double>(fit->inliers));
        plane_accuracy(r, fit->plane.m, fit->plane.d);
        out.push_back(r);
      }
      return out;
    });
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  if (o.has("raycast")) raycast_task(o);
  if (o.has("plane")) plane_task(o);
  if (o.has("mesh")) mesh_task(o);
  return 0;
}
