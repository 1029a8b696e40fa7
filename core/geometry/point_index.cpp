#include "geometry/point_index.h"

#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace parallax {

namespace {
struct Adaptor {
  const std::vector<Eigen::Vector3f>* pts;
  size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(size_t i, size_t d) const { return (*pts)[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3>;
}  // namespace

struct PointIndex::Impl {
  Adaptor adaptor;
  Tree tree;
  explicit Impl(const std::vector<Eigen::Vector3f>& p) : adaptor{&p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree.buildIndex();
  }
};

PointIndex::PointIndex(const std::vector<Eigen::Vector3f>& points) : impl_(std::make_unique<Impl>(points)) {}
PointIndex::~PointIndex() = default;

float PointIndex::nearestDistance(const Eigen::Vector3f& q) const {
  if (impl_->adaptor.pts->empty()) return std::numeric_limits<float>::infinity();
  uint32_t i = 0;
  float d2 = 0;
  impl_->tree.knnSearch(q.data(), 1, &i, &d2);
  return std::sqrt(d2);
}

size_t PointIndex::knn(const Eigen::Vector3f& q, size_t k, uint32_t* indices, float* dist2) const {
  if (impl_->adaptor.pts->empty()) return 0;
  return impl_->tree.knnSearch(q.data(), k, indices, dist2);
}

}  // namespace parallax
