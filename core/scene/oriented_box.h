#pragma once
// A box in any orientation: the region of interest a reconstruction keeps.
#include <Eigen/Core>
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
  nlohmann::json toJson() const;
  // Throws Error naming `where` when a field is missing, the size is not positive or the axes are
  // no rotation.
  static OrientedBox fromJson(const nlohmann::json& j, const std::string& where);
};

}  // namespace parallax
