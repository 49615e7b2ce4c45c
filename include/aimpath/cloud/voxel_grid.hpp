// Voxel-grid downsampling: one point per occupied cube, as PCL's VoxelGrid filter does.
#pragma once

#include "aimpath/core/types.hpp"

namespace aimpath::cloud {

/// Centroid of the finite points in each occupied axis-aligned cube of edge voxel_size
/// (metres; cubes aligned on the cloud's bounding-box minimum). The result is
/// unorganized, ordered by voxel (x fastest, then y, z). Throws InputError naming
/// voxel_size when it is <= 0, not finite, or so small that a cube index overflows.
PointCloud voxel_downsample(const PointCloud& cloud, double voxel_size);

}  // namespace aimpath::cloud
