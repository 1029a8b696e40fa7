#include "camera/camera.h"

#include <algorithm>

#include "base/error.h"

namespace parallax {

std::string cameraModelName(CameraModel m) {
  switch (m) {
    case CameraModel::SimplePinhole: return "SIMPLE_PINHOLE";
    case CameraModel::Pinhole: return "PINHOLE";
    case CameraModel::SimpleRadial: return "SIMPLE_RADIAL";
    case CameraModel::Radial: return "RADIAL";
    case CameraModel::OpenCV: return "OPENCV";
  }
  return "UNKNOWN";
}

CameraModel cameraModelFromName(const std::string& name) {
  for (int i = 0; i <= 4; ++i)
    if (cameraModelName(static_cast<CameraModel>(i)) == name) return static_cast<CameraModel>(i);
  throw Error("camera model '" + name + "'", "unknown (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV)");
}

int cameraModelParamCount(CameraModel m) {
  switch (m) {
    case CameraModel::SimplePinhole: return 3;
    case CameraModel::Pinhole: return 4;
    case CameraModel::SimpleRadial: return 4;
    case CameraModel::Radial: return 5;
    case CameraModel::OpenCV: return 8;
  }
  return 0;
}

Camera Camera::makeRadial(int width, int height, double focal) {
  Camera c;
  c.model = CameraModel::Radial;
  c.width = width;
  c.height = height;
  c.params = {focal, width / 2.0 - 0.5, height / 2.0 - 0.5, 0.0, 0.0};
  return c;
}

namespace {
// Models with separate fx, fy put the principal point at params[2..3], the others at [1..2].
int principalPointIndex(CameraModel m) { return (m == CameraModel::Pinhole || m == CameraModel::OpenCV) ? 2 : 1; }
}  // namespace

double Camera::focalX() const { return params[0]; }
double Camera::focalY() const { return principalPointIndex(model) == 2 ? params[1] : params[0]; }
double Camera::cx() const { return params[principalPointIndex(model)]; }
double Camera::cy() const { return params[principalPointIndex(model) + 1]; }

void Camera::shiftPrincipalPoint(double d) {
  params[principalPointIndex(model)] += d;
  params[principalPointIndex(model) + 1] += d;
}

namespace {
// Distortion of normalised coordinates; returns distorted point.
Eigen::Vector2d distort(const Camera& c, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y(), r2 = x * x + y * y;
  switch (c.model) {
    case CameraModel::SimplePinhole:
    case CameraModel::Pinhole: return n;
    case CameraModel::SimpleRadial: return n * (1 + c.params[3] * r2);
    case CameraModel::Radial: return n * (1 + c.params[3] * r2 + c.params[4] * r2 * r2);
    case CameraModel::OpenCV: {
      const double k1 = c.params[4], k2 = c.params[5], p1 = c.params[6], p2 = c.params[7];
      const double radial = 1 + k1 * r2 + k2 * r2 * r2;
      return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
              y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
    }
  }
  return n;
}
}  // namespace

Eigen::Vector2d Camera::project(const Eigen::Vector2d& normalized) const {
  const Eigen::Vector2d d = distort(*this, normalized);
  return {focalX() * d.x() + cx(), focalY() * d.y() + cy()};
}

Eigen::Vector2d Camera::unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d target((pixel.x() - cx()) / focalX(), (pixel.y() - cy()) / focalY());
  Eigen::Vector2d n = target;
  if (model == CameraModel::SimplePinhole || model == CameraModel::Pinhole) return n;
  // Newton-free fixed point: n <- n + (target - distort(n)); converges for moderate distortion.
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d err = target - distort(*this, n);
    n += err;
    if (err.squaredNorm() < 1e-20) break;
  }
  return n;
}

Camera Camera::asRadial() const {
  Camera c = *this;
  c.model = CameraModel::Radial;
  double k1 = 0, k2 = 0;
  if (model == CameraModel::SimpleRadial) k1 = params[3];
  if (model == CameraModel::Radial) { k1 = params[3]; k2 = params[4]; }
  if (model == CameraModel::OpenCV) { k1 = params[4]; k2 = params[5]; }
  c.params = {0.5 * (focalX() + focalY()), cx(), cy(), k1, k2};
  return c;
}

}  // namespace parallax
