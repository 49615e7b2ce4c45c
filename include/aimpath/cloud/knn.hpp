// Nearest-neighbour queries over the finite points of a cloud (a nanoflann KD-tree).
// Built once and immutable afterwards, so one index can be shared by threads; the
// outlier filter, the spacing estimate, meshing and normal estimation all query it.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "aimpath/core/types.hpp"

namespace aimpath::cloud {

/// One neighbour of a query: index into the cloud the index was built from (its grid
/// place for an organized cloud) and the squared Euclidean distance to the query.
struct Neighbour {
  std::size_t index = 0;
  double distance_sq = 0.0;
};

/// KD-tree over the finite points of a PointCloud. The points are copied, so the cloud
/// may go away after construction. Queries are const and safe to run concurrently.
class KnnIndex {
 public:
  /// Indexes every finite point of cloud (NaN grid places of an organized cloud are
  /// skipped). An empty cloud gives an empty index whose queries return nothing.
  explicit KnnIndex(const PointCloud& cloud);
  ~KnnIndex();
  KnnIndex(KnnIndex&&) noexcept;
  KnnIndex& operator=(KnnIndex&&) noexcept;
  KnnIndex(const KnnIndex&) = delete;
  KnnIndex& operator=(const KnnIndex&) = delete;

  /// Number of indexed (finite) points.
  std::size_t size() const;
  bool empty() const { return size() == 0; }

  /// Indexed points in index order (slot s); cloud_index(s) is its place in the cloud.
  const std::vector<Vec3>& points() const;
  std::size_t cloud_index(std::size_t slot) const;

  /// The min(k, size()) points nearest to p_V, nearest first. A query point that is in
  /// the cloud is returned as its own neighbour at distance 0; ask for k + 1 to skip it.
  std::vector<Neighbour> knn(const Vec3& p_V, std::size_t k) const;
  /// As above, into out (cleared first) so a loop can reuse one buffer.
  void knn(const Vec3& p_V, std::size_t k, std::vector<Neighbour>& out) const;

  /// Every point within radius (inclusive) of p_V, nearest first. radius < 0 gives none.
  std::vector<Neighbour> radius(const Vec3& p_V, double radius) const;
  void radius(const Vec3& p_V, double radius, std::vector<Neighbour>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aimpath::cloud
