#pragma once
// Nearest-neighbour queries on a set of 3D points (nanoflann kd-tree). The points must outlive the index.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace parallax {

class PointIndex {
 public:
  explicit PointIndex(const std::vector<Eigen::Vector3f>& points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;
  // Distance to the nearest point (infinity when the set is empty).
  float nearestDistance(const Eigen::Vector3f& q) const;
  // Up to k nearest (indices and squared distances, nearest first); returns how many.
  size_t knn(const Eigen::Vector3f& q, size_t k, uint32_t* indices, float* dist2) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace parallax
