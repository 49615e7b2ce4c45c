// Statistical outlier removal with PCL's StatisticalOutlierRemoval semantics.
#pragma once

#include <cstddef>

#include "aimpath/core/types.hpp"

namespace aimpath::cloud {

struct OutlierRemoval {
  PointCloud cloud;         // the kept points (see remove_statistical_outliers)
  std::size_t removed = 0;  // points dropped (or invalidated) by the statistical test
};

/// For each finite point, the mean distance to its k nearest other points; a point is an
/// outlier when that mean exceeds the global mean + std_ratio · (sample) standard
/// deviation of the means. Unorganized input: outliers (and any non-finite point) are
/// dropped; organized input: outliers become NaN so the grid keeps its shape.
/// Clouds with fewer than k + 1 finite points use the neighbours there are.
/// Throws InputError naming k when k == 0, std_ratio when it is not finite.
OutlierRemoval remove_statistical_outliers(const PointCloud& cloud, std::size_t k, double std_ratio);

}  // namespace aimpath::cloud
