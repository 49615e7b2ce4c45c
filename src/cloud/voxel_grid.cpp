#include "aimpath/cloud/voxel_grid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <sstream>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {
namespace {

// Cube indices stay far inside int64 so floor() results convert exactly.
constexpr double kMaxCellsPerAxis = 1e15;

using VoxelKey = std::array<std::int64_t, 3>;

}  // namespace

PointCloud voxel_downsample(const PointCloud& cloud, double voxel_size) {
  if (!std::isfinite(voxel_size) || voxel_size <= 0.0) {
    std::ostringstream msg;
    msg << "voxel_size: " << voxel_size << ", expected a finite value > 0 (metres)";
    throw InputError(msg.str());
  }
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  std::vector<std::size_t> finite;
  finite.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3& p = cloud.points[i];
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    finite.push_back(i);
  }
  PointCloud out;
  if (finite.empty()) return out;
  if (((hi - lo) / voxel_size).maxCoeff() >= kMaxCellsPerAxis) {
    std::ostringstream msg;
    msg << "voxel_size: " << voxel_size << " is too small for the cloud's extent "
        << (hi - lo).maxCoeff() << " m (more than 1e15 cubes per axis)";
    throw InputError(msg.str());
  }

  // Points are accumulated relative to the bounding-box minimum: georeferenced clouds
  // lie 1e5-1e6 m from the origin, where summing raw coordinates loses millimetres.
  std::vector<VoxelKey> keys(finite.size());
  for (std::size_t j = 0; j < finite.size(); ++j) {
    const Vec3 q = (cloud.points[finite[j]] - lo) / voxel_size;
    keys[j] = {static_cast<std::int64_t>(std::floor(q.z())), static_cast<std::int64_t>(std::floor(q.y())),
               static_cast<std::int64_t>(std::floor(q.x()))};
  }
  std::vector<std::size_t> order(finite.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });

  for (std::size_t begin = 0; begin < order.size();) {
    std::size_t end = begin;
    Vec3 sum = Vec3::Zero();
    while (end < order.size() && keys[order[end]] == keys[order[begin]]) {
      sum += cloud.points[finite[order[end]]] - lo;
      ++end;
    }
    out.points.push_back(lo + sum / static_cast<double>(end - begin));
    begin = end;
  }
  out.width = out.points.size();
  out.height = 1;
  return out;
}

}  // namespace aimpath::cloud
