#include "aimpath/cloud/spacing.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "aimpath/core/error.hpp"

namespace aimpath::cloud {

double estimate_spacing(const PointCloud& cloud, const SpacingOptions& options) {
  return estimate_spacing(KnnIndex(cloud), options);
}

double estimate_spacing(const KnnIndex& index, const SpacingOptions& options) {
  const std::size_t n = index.size();
  if (n < 2) {
    std::ostringstream msg;
    msg << "point spacing: " << n << " finite point(s), at least 2 needed";
    throw ProcessingError(msg.str());
  }
  std::vector<std::size_t> slots(n);
  std::iota(slots.begin(), slots.end(), std::size_t{0});
  const std::size_t samples = std::max<std::size_t>(1, std::min(n, options.max_samples));
  if (samples < n) {
    // Partial Fisher-Yates: a uniform sample without repeats, reproducible by seed.
    std::mt19937_64 rng(options.seed);
    for (std::size_t i = 0; i < samples; ++i) {
      std::uniform_int_distribution<std::size_t> pick(i, n - 1);
      std::swap(slots[i], slots[pick(rng)]);
    }
    slots.resize(samples);
  }
  std::vector<double> nearest;
  nearest.reserve(samples);
  std::vector<Neighbour> nbrs;
  for (std::size_t s : slots) {
    index.knn(index.points()[s], 2, nbrs);
    const std::size_t self = index.cloud_index(s);
    // The query finds itself at distance 0; its duplicate would be found as well.
    const Neighbour& other = nbrs[0].index == self ? nbrs[1] : nbrs[0];
    nearest.push_back(std::sqrt(other.distance_sq));
  }
  const auto mid = nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2);
  std::nth_element(nearest.begin(), mid, nearest.end());
  if (nearest.size() % 2 == 1) return *mid;
  const double upper = *mid;
  const double lower = *std::max_element(nearest.begin(), mid);
  return 0.5 * (lower + upper);
}

}  // namespace aimpath::cloud
