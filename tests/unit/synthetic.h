#pragma once
// Small synthetic two- and multi-view setups with known truth, for the geometry kernels.
#include <Eigen/Geometry>

#include "eval/pose_eval.h"
#include <random>
#include <vector>

namespace parallax::test {

struct SynthView {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

inline SynthView lookAt(const Eigen::Vector3d& C, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - C).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1)).normalized();
  const Eigen::Vector3d y = z.cross(x);
  SynthView v;
  v.R.row(0) = x;
  v.R.row(1) = y;
  v.R.row(2) = z;
  v.t = -v.R * C;
  return v;
}

inline std::vector<Eigen::Vector3d> randomPoints(int n, std::mt19937& rng, double extent = 1.0) {
  std::uniform_real_distribution<double> u(-extent, extent);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

inline Eigen::Vector2d projectNormalized(const SynthView& v, const Eigen::Vector3d& X) {
  const Eigen::Vector3d p = v.R * X + v.t;
  return p.head<2>() / p.z();
}

inline double rotationErrorDeg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return rotationAngleDeg(A * B.transpose());
}

}  // namespace parallax::test
