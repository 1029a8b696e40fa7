#include "sfm/reprojection_cost.h"

#include <Eigen/Geometry>
#include <cmath>

namespace parallax {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

}  // namespace

void reprojectionResidual(const double* pose, const double* X, const double* cam, double u, double v, double* res,
                          double* J_pose, double* J_point, double* J_cam) {
  const Eigen::Map<const Eigen::Vector3d> w(pose), t(pose + 3), Xw(X);
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Eigen::Matrix3d W = skew(w);
  // Rotation, and below the left Jacobian of the exponential map (R(w + dw) = Exp(J dw) R(w)):
  // near zero their series, as Ceres's AngleAxisRotatePoint does.
  Eigen::Matrix3d R;
  if (theta2 > 1e-20) R = Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
  else R = Eigen::Matrix3d::Identity() + W;
  const Eigen::Vector3d RX = R * Xw;
  const Eigen::Vector3d p = RX + t;
  const double iz = 1.0 / p.z();
  const double x = p.x() * iz, y = p.y() * iz;
  const double f = cam[0], k1 = cam[3], k2 = cam[4];
  const double r2 = x * x + y * y;
  const double d = 1 + k1 * r2 + k2 * r2 * r2;
  res[0] = f * d * x + cam[1] - u;
  res[1] = f * d * y + cam[2] - v;
  if (J_cam) {
    Eigen::Map<Eigen::Matrix<double, 2, 5, Eigen::RowMajor>> J(J_cam);
    J << d * x, 1, 0, f * x * r2, f * x * r2 * r2,  //
        d * y, 0, 1, f * y * r2, f * y * r2 * r2;
  }
  if (!J_pose && !J_point) return;
  // d(u,v)/d(x,y), then d(x,y)/dp.
  const double g = 2 * (k1 + 2 * k2 * r2);  // d(d)/dx = g x, d(d)/dy = g y
  Eigen::Matrix2d A;
  A << f * (d + g * x * x), f * g * x * y, f * g * x * y, f * (d + g * y * y);
  Eigen::Matrix<double, 2, 3> B;
  B << iz, 0, -x * iz, 0, iz, -y * iz;
  const Eigen::Matrix<double, 2, 3> Dp = A * B;
  if (J_point) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(J_point);
    J = Dp * R;
  }
  if (J_pose) {
    Eigen::Matrix3d Jl;
    if (theta2 > 1e-12)
      Jl = Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / theta2 * W + (theta - std::sin(theta)) / (theta2 * theta) * W * W;
    else
      Jl = Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
    Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> J(J_pose);
    J.leftCols<3>() = -Dp * skew(RX) * Jl;
    J.rightCols<3>() = Dp;
  }
}

}  // namespace parallax
