#include "geometry/triangulation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace parallax {

Eigen::Vector3d triangulateMultiView(const std::vector<Matrix34d>& P, const std::vector<Eigen::Vector2d>& x) {
  Eigen::MatrixXd A(2 * P.size(), 4);
  for (size_t i = 0; i < P.size(); ++i) {
    A.row(2 * i) = x[i].x() * P[i].row(2) - P[i].row(0);
    A.row(2 * i + 1) = x[i].y() * P[i].row(2) - P[i].row(1);
  }
  // Row scaling keeps the least-squares problem well conditioned.
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    const double n = A.row(r).norm();
    if (n > 0) A.row(r) /= n;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  return X.head<3>() / X(3);
}

Eigen::Vector3d triangulateTwoView(const Matrix34d& P1, const Matrix34d& P2, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2) {
  Eigen::Matrix4d A;
  A.row(0) = x1.x() * P1.row(2) - P1.row(0);
  A.row(1) = x1.y() * P1.row(2) - P1.row(1);
  A.row(2) = x2.x() * P2.row(2) - P2.row(0);
  A.row(3) = x2.y() * P2.row(2) - P2.row(1);
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  return X.head<3>() / X(3);
}

double triangulationAngle(const Eigen::Vector3d& c1, const Eigen::Vector3d& c2, const Eigen::Vector3d& X) {
  const Eigen::Vector3d a = (c1 - X).normalized(), b = (c2 - X).normalized();
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

double pointDepth(const Matrix34d& P, const Eigen::Vector3d& X) { return P.row(2).dot(X.homogeneous()); }

}  // namespace parallax
