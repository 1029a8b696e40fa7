#pragma once
// A dense point cloud: positions, unit normals (zero when unknown) and colours, one entry per point.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace parallax {

struct PointCloud {
  std::vector<Eigen::Vector3f> xyz;
  std::vector<Eigen::Vector3f> normal;        // same size as xyz, or empty
  std::vector<std::array<uint8_t, 3>> rgb;    // same size as xyz, or empty

  size_t size() const { return xyz.size(); }
  bool hasNormals() const { return !normal.empty(); }
  bool hasColors() const { return !rgb.empty(); }
  void reserve(size_t n);
  // Keeps the points whose keep[i] is true (in order).
  void filter(const std::vector<bool>& keep);
};

}  // namespace parallax
