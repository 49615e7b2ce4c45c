// Typical distance between neighbouring points: scales meshing edge limits, voxel sizes
// and normal-estimation radii to the scan's resolution.
#pragma once

#include <cstddef>
#include <cstdint>

#include "aimpath/cloud/knn.hpp"
#include "aimpath/core/types.hpp"

namespace aimpath::cloud {

struct SpacingOptions {
  std::size_t max_samples = 20000;  // points whose nearest neighbour is measured
  std::uint64_t seed = 1;           // picks the sample when the cloud has more points
};

/// Median nearest-neighbour distance (metres) over the finite points, measured on a
/// seeded random sample of options.max_samples points when there are more (a point's
/// exact duplicate counts as its neighbour at distance 0). Throws ProcessingError when
/// fewer than 2 finite points exist.
double estimate_spacing(const PointCloud& cloud, const SpacingOptions& options = {});
/// As above over an index already built (avoids building a second KD-tree).
double estimate_spacing(const KnnIndex& index, const SpacingOptions& options = {});

}  // namespace aimpath::cloud
