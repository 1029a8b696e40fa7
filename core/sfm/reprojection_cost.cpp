#include "sfm/reprojection_cost.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace parallax {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

// The RADIAL projection of a camera-frame point p minus the observation (u, v), and what the
// derivatives need of it.
struct Projection {
  double x, y, r2, d;  // normalised coordinates, their squared radius, the distortion factor
};

Projection projectInCamera(const Eigen::Vector3d& p, const double* cam, double u, double v, double* res) {
  Projection q;
  const double iz = 1.0 / p.z();
  q.x = p.x() * iz, q.y = p.y() * iz;
  q.r2 = q.x * q.x + q.y * q.y;
  q.d = 1 + cam[3] * q.r2 + cam[4] * q.r2 * q.r2;
  res[0] = cam[0] * q.d * q.x + cam[1] - u;
  res[1] = cam[0] * q.d * q.y + cam[2] - v;
  return q;
}

// d(res)/dp: d(u,v)/d(x,y) times d(x,y)/dp.
Eigen::Matrix<double, 2, 3> projectionDerivative(const Eigen::Vector3d& p, const double* cam, const Projection& q) {
  const double f = cam[0], g = 2 * (cam[3] + 2 * cam[4] * q.r2);  // d(d)/dx = g x, d(d)/dy = g y
  const double iz = 1.0 / p.z();
  Eigen::Matrix2d A;
  A << f * (q.d + g * q.x * q.x), f * g * q.x * q.y, f * g * q.x * q.y, f * (q.d + g * q.y * q.y);
  Eigen::Matrix<double, 2, 3> B;
  B << iz, 0, -q.x * iz, 0, iz, -q.y * iz;
  return A * B;
}

}  // namespace

Eigen::Matrix3d angleAxisRotation(const double* w_in) {
  const Eigen::Map<const Eigen::Vector3d> w(w_in);
  const double theta2 = w.squaredNorm();
  if (theta2 > 1e-20) {
    const double theta = std::sqrt(theta2);
    return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
  }
  return Eigen::Matrix3d::Identity() + skew(w);
}

// The left Jacobian of the exponential map: R(w + dw) = Exp(Jl dw) R(w).
Eigen::Matrix3d leftJacobian(const double* w_in) {
  const Eigen::Map<const Eigen::Vector3d> w(w_in);
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d W = skew(w);
  if (theta2 > 1e-12) {
    const double theta = std::sqrt(theta2);
    return Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / theta2 * W + (theta - std::sin(theta)) / (theta2 * theta) * W * W;
  }
  return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
}

void PoseRotationCache::update(const double* pose) {
  if (pose[0] == w[0] && pose[1] == w[1] && pose[2] == w[2]) return;
  R = angleAxisRotation(pose);
  Jl = leftJacobian(pose);
  std::copy(pose, pose + 3, w);
}

void reprojectionResidual(const double* pose, const double* X, const double* cam, double u, double v, double* res,
                          double* J_pose, double* J_point, double* J_cam, PoseRotationCache* cache) {
  const Eigen::Map<const Eigen::Vector3d> t(pose + 3), Xw(X);
  if (cache) cache->update(pose);
  const Eigen::Matrix3d R = cache ? cache->R : angleAxisRotation(pose);
  const Eigen::Vector3d RX = R * Xw;
  const Eigen::Vector3d p = RX + t;
  const Projection q = projectInCamera(p, cam, u, v, res);
  if (J_cam) {
    const double f = cam[0], x = q.x, y = q.y, r2 = q.r2, d = q.d;
    Eigen::Map<Eigen::Matrix<double, 2, 5, Eigen::RowMajor>> J(J_cam);
    J << d * x, 1, 0, f * x * r2, f * x * r2 * r2,  //
        d * y, 0, 1, f * y * r2, f * y * r2 * r2;
  }
  if (!J_pose && !J_point) return;
  const Eigen::Matrix<double, 2, 3> Dp = projectionDerivative(p, cam, q);
  if (J_point) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(J_point);
    J = Dp * R;
  }
  if (J_pose) {
    const Eigen::Matrix3d Jl = cache ? cache->Jl : leftJacobian(pose);
    Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> J(J_pose);
    J.leftCols<3>() = -Dp * skew(RX) * Jl;
    J.rightCols<3>() = Dp;
  }
}

void pointResidual(const double* Rm, const double* t, const double* X, const double* cam, double u, double v, double* res,
                   double* J_point) {
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(Rm);
  const Eigen::Vector3d p = R * Eigen::Map<const Eigen::Vector3d>(X) + Eigen::Map<const Eigen::Vector3d>(t);
  const Projection q = projectInCamera(p, cam, u, v, res);
  if (!J_point) return;
  Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(J_point);
  J = projectionDerivative(p, cam, q) * R;
}

}  // namespace parallax
