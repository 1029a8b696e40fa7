#pragma once
// Linear (DLT) triangulation from two or more views, on normalised image coordinates, plus the
// triangulation angle used to reject points with too little parallax.
#include <Eigen/Core>
#include <vector>

namespace parallax {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

// P = [R | t] world-to-camera; x = normalised (undistorted) image point.
Eigen::Vector3d triangulateMultiView(const std::vector<Matrix34d>& P, const std::vector<Eigen::Vector2d>& x);
Eigen::Vector3d triangulateTwoView(const Matrix34d& P1, const Matrix34d& P2, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2);
// Angle (radians) at X between the rays to centres c1 and c2.
double triangulationAngle(const Eigen::Vector3d& c1, const Eigen::Vector3d& c2, const Eigen::Vector3d& X);
// Depth of X in front of camera P (positive when in front).
double pointDepth(const Matrix34d& P, const Eigen::Vector3d& X);

}  // namespace parallax
