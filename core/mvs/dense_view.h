#pragma once
// A view of the dense workspace: an undistorted pinhole camera (OpenCV pixel convention) with its
// pose, at the dense resolution.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "scene/reconstruction.h"

namespace parallax {

struct DenseView {
  int image_id = -1;
  std::string name;
  int width = 0, height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world -> camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d center() const { return -R.transpose() * t; }
  Eigen::Vector3d viewDirection() const { return R.row(2).transpose(); }
  // Pixel and depth of a world point; false when it lies behind the camera.
  bool project(const Eigen::Vector3d& X, Eigen::Vector2d* px, double* depth) const;
  // World point at pixel (x, y) and depth.
  Eigen::Vector3d unproject(double x, double y, double depth) const;
};

// The registered images of a pinhole model (every camera PINHOLE or SIMPLE_PINHOLE), in image-id order.
std::vector<DenseView> denseViewsOf(const Reconstruction& pinhole_model);

}  // namespace parallax
