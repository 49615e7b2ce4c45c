#include "aimpath/cloud/outlier_removal.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "aimpath/cloud/knn.hpp"
#include "aimpath/core/error.hpp"

namespace aimpath::cloud {

OutlierRemoval remove_statistical_outliers(const PointCloud& cloud, std::size_t k, double std_ratio) {
  if (k == 0) throw InputError("k: 0, expected >= 1 neighbours");
  if (!std::isfinite(std_ratio)) {
    std::ostringstream msg;
    msg << "std_ratio: " << std_ratio << ", expected a finite number";
    throw InputError(msg.str());
  }
  const KnnIndex index(cloud);
  const std::size_t n = index.size();

  // Mean distance from each indexed point to its k nearest other points.
  std::vector<double> mean_distance(n, 0.0);
  std::vector<Neighbour> nbrs;
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t self = index.cloud_index(s);
    index.knn(index.points()[s], k + 1, nbrs);
    double sum = 0.0;
    std::size_t used = 0;
    bool skipped_self = false;
    for (const Neighbour& nb : nbrs) {
      // Skip the query itself once; an exact duplicate elsewhere is a real neighbour.
      if (!skipped_self && nb.index == self) {
        skipped_self = true;
        continue;
      }
      if (used == k) break;
      sum += std::sqrt(nb.distance_sq);
      ++used;
    }
    mean_distance[s] = used > 0 ? sum / static_cast<double>(used) : 0.0;
  }

  double threshold = std::numeric_limits<double>::infinity();
  if (n >= 2) {
    double sum = 0.0;
    for (double m : mean_distance) sum += m;
    const double mean = sum / static_cast<double>(n);
    double sq = 0.0;
    for (double m : mean_distance) sq += (m - mean) * (m - mean);
    const double stddev = std::sqrt(sq / static_cast<double>(n - 1));
    threshold = mean + std_ratio * stddev;
  }

  OutlierRemoval result;
  if (cloud.organized()) {
    result.cloud = cloud;
    for (std::size_t s = 0; s < n; ++s) {
      if (mean_distance[s] > threshold) {
        result.cloud.points[index.cloud_index(s)] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
        ++result.removed;
      }
    }
    return result;
  }
  result.cloud.points.reserve(n);
  for (std::size_t s = 0; s < n; ++s) {
    if (mean_distance[s] > threshold) {
      ++result.removed;
    } else {
      result.cloud.points.push_back(index.points()[s]);
    }
  }
  result.cloud.width = result.cloud.points.size();
  result.cloud.height = 1;
  return result;
}

}  // namespace aimpath::cloud
