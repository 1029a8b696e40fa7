#pragma once
// A box in any orientation: the region of interest a reconstruction keeps.
#include <Eigen/Core>
#include <array>
#include <filesystem>

#include <nlohmann/json.hpp>

namespace parallax {

struct OrientedBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();          // edge lengths along the box's axes
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();      // rows: the box's axes in the world

  bool contains(const Eigen::Vector3d& x) const {
    const Eigen::Vector3d q = axes * (x - centre);
    return (q.cwiseAbs().array() <= 0.5 * size.array()).all();
  }
  double volume() const { return size.prod(); }
  // The eight corners; corner k is at -/+ half the size along axis i as bit i of k is 0 / 1.
  std::array<Eigen::Vector3d, 8> corners() const {
    std::array<Eigen::Vector3d, 8> c;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d q(k & 1 ? 0.5 : -0.5, k & 2 ? 0.5 : -0.5, k & 4 ? 0.5 : -0.5);
      c[k] = centre + axes.transpose() * q.cwiseProduct(size);
    }
    return c;
  }
  nlohmann::json toJson() const;
  // Throws Error naming `where` when a field is missing, the size is not positive or the axes are
  // no rotation.
  static OrientedBox fromJson(const nlohmann::json& j, const std::string& where);
};

}  // namespace parallax
