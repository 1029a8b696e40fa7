#pragma once
// A stereo measurement (u, v, d) of a rectified rig, its 3D point in the left camera and the
// covariance of that point, propagated from the pointing error (u, v) and the matching error (d)
// through the Jacobian of (u, v, d) -> (x, y, z) (Alcantarilla et al., eq. 1-4).
#include <Eigen/Core>

#include "stereo/stereo_rig.h"

namespace parallax {

struct StereoErrors {
  double sigma_pointing = 0.5;  // px, calibration inaccuracy in u and v
  double sigma_matching = 1.0;  // px, stereo matching inaccuracy in d
};

inline Eigen::Vector3d stereoPoint(const StereoRig& rig, double u, double v, double d) {
  const double z = rig.fx * rig.baseline / d;
  return {(u - rig.cx) * z / rig.fx, (v - rig.cy) * z / rig.fy, z};
}

inline Eigen::Matrix3d stereoJacobian(const StereoRig& rig, double u, double v, double d) {
  const double b = rig.baseline, k = rig.fx / rig.fy;
  Eigen::Matrix3d J;
  J << b / d, 0, -(u - rig.cx) * b / (d * d),
       0, k * b / d, -(v - rig.cy) * k * b / (d * d),
       0, 0, -rig.fx * b / (d * d);
  return J;
}

inline Eigen::Matrix3d stereoCovariance(const StereoRig& rig, const StereoErrors& e, double u, double v, double d) {
  const Eigen::Matrix3d J = stereoJacobian(rig, u, v, d);
  const Eigen::Vector3d s(e.sigma_pointing * e.sigma_pointing, e.sigma_pointing * e.sigma_pointing, e.sigma_matching * e.sigma_matching);
  return J * s.asDiagonal() * J.transpose();
}

// trace(J S J^T) without forming the matrix: the sum over the columns of J of sigma^2 |column|^2.
inline double stereoCovarianceTrace(const StereoRig& rig, const StereoErrors& e, double u, double v, double d) {
  const double b = rig.baseline, k = rig.fx / rig.fy, d2 = d * d;
  const double sp2 = e.sigma_pointing * e.sigma_pointing, sm2 = e.sigma_matching * e.sigma_matching;
  const double cu = b / d, cv = k * b / d;
  const double dx = (u - rig.cx) * b / d2, dy = (v - rig.cy) * k * b / d2, dz = rig.fx * b / d2;
  return sp2 * (cu * cu + cv * cv) + sm2 * (dx * dx + dy * dy + dz * dz);
}

}  // namespace parallax
