// Open3D 0.16's side: t::geometry::RaycastingScene (Embree inside; 1 device
// thread, CastRays on 1 thread), ball pivoting (normals by EstimateNormals, k = 20,
// oriented up; radii 1 and 2 point spacings) on the smaller clouds, and
// PointCloud::SegmentPlane (1.5 cm, 3 points, 200 iterations). Same inputs as peers_aimpath.
//   peers_open3d [--max-exp 6] [--bpa-max-exp 5] [--tasks raycast,mesh,plane] [--repeats 2]
// Run with OMP_NUM_THREADS=1 (scripts/bench-peers does) for one-thread figures; the times
// are process CPU time in any case.
#include <open3d/core/Tensor.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/t/geometry/RaycastingScene.h>
#include <open3d/utility/Logging.h>
#include <open3d/utility/Random.h>

#include <optional>

#include "tasks.hpp"

namespace {

using namespace aimpath;
using namespace aimpath::bench;
namespace core = open3d::core;

core::Tensor rays_tensor(const std::vector<raycast::Ray>& rays) {
  core::Tensor t = core::Tensor::Empty({static_cast<int64_t>(rays.size()), 6}, core::Float32);
  auto* p = t.GetDataPtr<float>();
  for (std::size_t i = 0; i < rays.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      p[6 * i + k] = static_cast<float>(rays[i].origin[k]);
      p[6 * i + 3 + k] = static_cast<float>(rays[i].direction[k]);
    }
  return t;
}

void raycast_task(const Options& o) {
  const std::vector<RaySet> sets = ray_sets(o.rays_side);
  for (const double size : o.sizes()) {
    const TriangleMesh mesh = seabed(seabed_side(size));
    const double tris = static_cast<double>(mesh.faces.size());
    run_isolated("open3d raycasting " + std::to_string(mesh.faces.size()), [&] {
      std::vector<Record> out;
      core::Tensor v = core::Tensor::Empty({static_cast<int64_t>(mesh.vertices.size()), 3}, core::Float32);
      core::Tensor f = core::Tensor::Empty({static_cast<int64_t>(mesh.faces.size()), 3}, core::UInt32);
      for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
        for (int k = 0; k < 3; ++k) v.GetDataPtr<float>()[3 * i + k] = static_cast<float>(mesh.vertices[i][k]);
      for (std::size_t i = 0; i < mesh.faces.size(); ++i)
        for (int k = 0; k < 3; ++k) f.GetDataPtr<uint32_t>()[3 * i + k] = mesh.faces[i][k];
      const core::Tensor one_ray = rays_tensor({sets[0].rays[0]});
      std::optional<open3d::t::geometry::RaycastingScene> scene;
      // The scene is committed (the BVH built) at the first cast: time adding + one ray.
      const Timing build = best_of(o.repeats, [&] {
        scene.emplace(1);
        scene->AddTriangles(v, f);
        scene->CastRays(one_ray, 1);
      });
      Record b{"build", "open3d", tris};
      b.timed(build, tris).num("triangles", tris);
      b.peak_mb = peak_so_far_mb();
      out.push_back(b);
      for (const RaySet& set : sets) {
        const core::Tensor rays = rays_tensor(set.rays);
        std::size_t hits = 0;
        const Timing t = best_of(o.repeats, [&] {
          const auto result = scene->CastRays(rays, 1);
          const core::Tensor& ids = result.at("geometry_ids");
          const auto* id = ids.GetDataPtr<uint32_t>();
          const auto* th = result.at("t_hit").GetDataPtr<float>();
          hits = 0;
          for (int64_t i = 0; i < ids.NumElements(); ++i)
            hits += id[i] != open3d::t::geometry::RaycastingScene::INVALID_ID() && std::isfinite(th[i]);
        });
        const double n = static_cast<double>(set.rays.size());
        Record r{set.task, "open3d", tris};
        r.timed(t, n).num("rays", n).num("hits", static_cast<double>(hits));
        // Debian's Open3D 0.16 with the system Embree 3.13 was seen to miss every ray (even
        // one straight at a single triangle, where ComputeDistance works): such rows are
        // kept in the JSON but marked invalid, and left out of the tables and plots.
        if (hits == 0) r.num("valid", 0).str("note", "no ray hit: RaycastingScene broken on this install");
        out.push_back(r);
      }
      return out;
    });
  }
}

open3d::geometry::PointCloud to_open3d(const PointCloud& cloud) {
  open3d::geometry::PointCloud pcd;
  pcd.points_.assign(cloud.points.begin(), cloud.points.end());
  return pcd;
}

void mesh_task(const Options& o) {
  for (int e = 3; e <= std::min(o.max_exp, o.bpa_max_exp); ++e) {
    const PointCloud cloud = unorganized(static_cast<std::size_t>(std::pow(10.0, e)));
    const double spacing = 10.0 / std::sqrt(static_cast<double>(cloud.size()));
    run_isolated("open3d ball pivoting " + std::to_string(cloud.size()), [&] {
      std::shared_ptr<open3d::geometry::TriangleMesh> mesh;
      double normals_cpu = 0.0;
      const Timing t = best_of(o.repeats, [&] {
        const double c0 = cpu_seconds();
        open3d::geometry::PointCloud pcd = to_open3d(cloud);
        pcd.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(20));
        pcd.OrientNormalsToAlignWithDirection(Eigen::Vector3d(0.0, 0.0, 1.0));
        normals_cpu = cpu_seconds() - c0;
        mesh = open3d::geometry::TriangleMesh::CreateFromPointCloudBallPivoting(pcd, {spacing, 2.0 * spacing});
      });
      Record r{"mesh_unorganized", "open3d-bpa", static_cast<double>(cloud.size())};
      r.timed(t, static_cast<double>(cloud.size()));
      coverage(r, cloud.size(), mesh->triangles_.size(), total_area(mesh->triangles_.size(), [&](std::size_t i) {
                 const Eigen::Vector3i& tri = mesh->triangles_[i];
                 return std::array<Vec3, 3>{mesh->vertices_[tri[0]], mesh->vertices_[tri[1]], mesh->vertices_[tri[2]]};
               }));
      r.num("normals_cpu_seconds", normals_cpu);
      return std::vector<Record>{r};
    });
  }
}

void plane_task(const Options& o) {
  for (int e = 3; e <= std::min(o.max_exp + 1, 7); ++e) {
    const PointCloud cloud = bottom(static_cast<std::size_t>(std::pow(10.0, e)), false);
    run_isolated("open3d segment_plane " + std::to_string(cloud.size()), [&] {
      const open3d::geometry::PointCloud pcd = to_open3d(cloud);
      Eigen::Vector4d plane;
      std::size_t inliers = 0;
      const Timing t = best_of(o.repeats, [&] {
        open3d::utility::random::Seed(1);
        const auto [model, indices] = pcd.SegmentPlane(0.015, 3, 200);
        plane = model;
        inliers = indices.size();
      });
      Record r{"plane_fit", "open3d", static_cast<double>(cloud.size())};
      r.timed(t, static_cast<double>(cloud.size())).num("inliers", static_cast<double>(inliers));
      plane_accuracy(r, plane.head<3>(), -plane[3]);
      return std::vector<Record>{r};
    });
  }
}

}  // namespace

int main(int argc, char** argv) {
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  const Options o = parse_options(argc, argv);
  if (o.has("raycast")) raycast_task(o);
  if (o.has("plane")) plane_task(o);
  if (o.has("mesh")) mesh_task(o);
  return 0;
}
