// PCL 1.13's side: GreedyProjectionTriangulation with normal estimation (the
// paper's meshing) on the unorganized seabed points, and SACSegmentation (SACMODEL_PLANE,
// SAC_RANSAC, at most 200 iterations, 1.5 cm = 3 sigma threshold, coefficients optimized)
// on the tilted bottom with outliers. Same inputs as peers_aimpath. JSON lines on stdout.
//   peers_pcl [--max-exp 6] [--gp3-max-exp 5] [--tasks mesh,plane] [--repeats 2]
#include <pcl/features/normal_3d.h>
#include <pcl/common/io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/gp3.h>

#include "tasks.hpp"

namespace {

using namespace aimpath;
using namespace aimpath::bench;

template <class P>
typename pcl::PointCloud<P>::Ptr to_pcl(const PointCloud& cloud) {
  typename pcl::PointCloud<P>::Ptr out(new pcl::PointCloud<P>);
  out->reserve(cloud.size());
  for (const Vec3& p : cloud.points) {
    P q;
    q.x = static_cast<float>(p.x());
    q.y = static_cast<float>(p.y());
    q.z = static_cast<float>(p.z());
    out->push_back(q);
  }
  return out;
}

void mesh_task(const Options& o) {
  for (int e = 3; e <= std::min(o.max_exp, o.gp3_max_exp); ++e) {
    const PointCloud cloud = unorganized(static_cast<std::size_t>(std::pow(10.0, e)));
    const double spacing = 10.0 / std::sqrt(static_cast<double>(cloud.size()));
    run_isolated("pcl gp3 " + std::to_string(cloud.size()), [&] {
      const auto xyz = to_pcl<pcl::PointXYZ>(cloud);
      pcl::PolygonMesh mesh;
      double normals_cpu = 0.0;
      const int repeats = cloud.size() >= 1000000 ? 1 : o.repeats;
      const Timing t = best_of(repeats, [&] {
        const double c0 = cpu_seconds();
        pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
        pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
        pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
        ne.setInputCloud(xyz);
        ne.setSearchMethod(tree);
        ne.setKSearch(20);
        ne.compute(*normals);
        normals_cpu = cpu_seconds() - c0;
        pcl::PointCloud<pcl::PointNormal>::Ptr with_normals(new pcl::PointCloud<pcl::PointNormal>);
        pcl::concatenateFields(*xyz, *normals, *with_normals);
        pcl::search::KdTree<pcl::PointNormal>::Ptr tree2(new pcl::search::KdTree<pcl::PointNormal>);
        tree2->setInputCloud(with_normals);
        pcl::GreedyProjectionTriangulation<pcl::PointNormal> gp3;
        gp3.setSearchRadius(4.0 * spacing);
        gp3.setMu(2.5);
        gp3.setMaximumNearestNeighbors(100);
        gp3.setMaximumSurfaceAngle(M_PI / 4);
        gp3.setMinimumAngle(M_PI / 18);
        gp3.setMaximumAngle(2 * M_PI / 3);
        gp3.setNormalConsistency(false);
        gp3.setInputCloud(with_normals);
        gp3.setSearchMethod(tree2);
        mesh = pcl::PolygonMesh();
        gp3.reconstruct(mesh);
      });
      std::size_t faces = 0;
      const double area = total_area(mesh.polygons.size(), [&](std::size_t i) {
        const auto& v = mesh.polygons[i].vertices;
        if (v.size() != 3) return std::array<Vec3, 3>{Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
        ++faces;
        return std::array<Vec3, 3>{cloud.points[v[0]], cloud.points[v[1]], cloud.points[v[2]]};
      });
      Record r{"mesh_unorganized", "pcl-gp3", static_cast<double>(cloud.size())};
      r.timed(t, static_cast<double>(cloud.size()));
      coverage(r, cloud.size(), faces, area);
      r.num("normals_cpu_seconds", normals_cpu);
      return std::vector<Record>{r};
    });
  }
}

void plane_task(const Options& o) {
  for (int e = 3; e <= std::min(o.max_exp + 1, 7); ++e) {
    const PointCloud cloud = bottom(static_cast<std::size_t>(std::pow(10.0, e)), false);
    run_isolated("pcl sac " + std::to_string(cloud.size()), [&] {
      const auto xyz = to_pcl<pcl::PointXYZ>(cloud);
      pcl::ModelCoefficients coefficients;
      pcl::PointIndices inliers;
      const Timing t = best_of(o.repeats, [&] {
        pcl::SACSegmentation<pcl::PointXYZ> seg;
        seg.setOptimizeCoefficients(true);
        seg.setModelType(pcl::SACMODEL_PLANE);
        seg.setMethodType(pcl::SAC_RANSAC);
        seg.setMaxIterations(200);
        seg.setDistanceThreshold(0.015);
        seg.setInputCloud(xyz);
        seg.segment(inliers, coefficients);
      });
      Record r{"plane_fit", "pcl-sac", static_cast<double>(cloud.size())};
      r.timed(t, static_cast<double>(cloud.size())).num("inliers", static_cast<double>(inliers.indices.size()));
      if (coefficients.values.size() == 4) {
        const auto& c = coefficients.values;
        plane_accuracy(r, Vec3(c[0], c[1], c[2]), -static_cast<double>(c[3]));
      }
      return std::vector<Record>{r};
    });
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  if (o.has("plane")) plane_task(o);
  if (o.has("mesh")) mesh_task(o);
  return 0;
}
