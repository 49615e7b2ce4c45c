#include "aimpath/cloud/knn.hpp"

#include <nanoflann.hpp>

#include <cmath>
#include <utility>

namespace aimpath::cloud {
namespace {

// nanoflann's dataset adaptor over our contiguous Vec3 storage.
struct PointsAdaptor {
  const std::vector<Vec3>* points = nullptr;

  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][static_cast<Eigen::Index>(dim)]; }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox& /*bb*/) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointsAdaptor>,
                                                 PointsAdaptor, 3, std::size_t>;

constexpr std::size_t kLeafMaxSize = 16;

}  // namespace

struct KnnIndex::Impl {
  std::vector<Vec3> points;
  std::vector<std::size_t> cloud_index;
  PointsAdaptor adaptor;
  std::unique_ptr<Tree> tree;  // null when empty: nanoflann does not handle 0 points
};

KnnIndex::KnnIndex(const PointCloud& cloud) : impl_(std::make_unique<Impl>()) {
  impl_->points.reserve(cloud.size());
  impl_->cloud_index.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3& p = cloud.points[i];
    if (p.allFinite()) {
      impl_->points.push_back(p);
      impl_->cloud_index.push_back(i);
    }
  }
  impl_->adaptor.points = &impl_->points;
  if (!impl_->points.empty()) {
    impl_->tree = std::make_unique<Tree>(3, impl_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafMaxSize));
  }
}

KnnIndex::~KnnIndex() = default;
KnnIndex::KnnIndex(KnnIndex&&) noexcept = default;
KnnIndex& KnnIndex::operator=(KnnIndex&&) noexcept = default;

std::size_t KnnIndex::size() const { return impl_->points.size(); }
const std::vector<Vec3>& KnnIndex::points() const { return impl_->points; }
std::size_t KnnIndex::cloud_index(std::size_t slot) const { return impl_->cloud_index.at(slot); }

std::vector<Neighbour> KnnIndex::knn(const Vec3& p_V, std::size_t k) const {
  std::vector<Neighbour> out;
  knn(p_V, k, out);
  return out;
}

void KnnIndex::knn(const Vec3& p_V, std::size_t k, std::vector<Neighbour>& out) const {
  out.clear();
  if (!impl_->tree || k == 0) return;
  k = std::min(k, impl_->points.size());
  // Thread-local scratch keeps the hot loop (one query per point) free of allocations.
  thread_local std::vector<std::size_t> slots;
  thread_local std::vector<double> dist_sq;
  slots.resize(k);
  dist_sq.resize(k);
  const std::size_t found = impl_->tree->knnSearch(p_V.data(), k, slots.data(), dist_sq.data());
  out.resize(found);
  for (std::size_t i = 0; i < found; ++i) out[i] = {impl_->cloud_index[slots[i]], dist_sq[i]};
}

std::vector<Neighbour> KnnIndex::radius(const Vec3& p_V, double radius) const {
  std::vector<Neighbour> out;
  this->radius(p_V, radius, out);
  return out;
}

void KnnIndex::radius(const Vec3& p_V, double radius, std::vector<Neighbour>& out) const {
  out.clear();
  if (!impl_->tree || !(radius >= 0.0)) return;
  thread_local std::vector<std::pair<std::size_t, double>> found;
  found.clear();
  // nanoflann's radius is squared for the L2 metrics; its test is strict (<), so widen
  // by one ulp to make the documented bound inclusive.
  const double r_sq = std::nextafter(radius * radius, HUGE_VAL);
  impl_->tree->radiusSearch(p_V.data(), r_sq, found, nanoflann::SearchParams(32, 0.0f, true));
  out.reserve(found.size());
  for (const auto& [slot, d_sq] : found) {
    if (d_sq <= radius * radius) out.push_back({impl_->cloud_index[slot], d_sq});
  }
}

}  // namespace aimpath::cloud
