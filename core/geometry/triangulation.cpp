#include "geometry/triangulation.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace parallax {

Eigen::Vector3d triangulateMultiView(const std::vector<Matrix34d>& P, const std::vector<Eigen::Vector2d>& x) {
  // The DLT's rows, each scaled to unit norm (which keeps the least-squares problem well
  // conditioned), summed into the 4x4 normal matrix: its eigenvector of the smallest eigenvalue is
  // A's right singular vector of the smallest singular value: a fixed-size eigensolver, half the
  // time of the SVD of the 2N x 4 matrix for the same points.
  Eigen::Matrix4d N = Eigen::Matrix4d::Zero();
  for (size_t i = 0; i < P.size(); ++i) {
    for (int k = 0; k < 2; ++k) {
      Eigen::RowVector4d r = x[i][k] * P[i].row(2) - P[i].row(k);
      const double n = r.norm();
      if (n > 0) r /= n;
      N.noalias() += r.transpose() * r;
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(N);
  const Eigen::Vector4d X = eig.eigenvectors().col(0);  // eigenvalues in increasing order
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
