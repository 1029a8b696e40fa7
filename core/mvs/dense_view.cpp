#include "mvs/dense_view.h"

#include "base/error.h"

namespace parallax {

bool DenseView::project(const Eigen::Vector3d& X, Eigen::Vector2d* px, double* depth) const {
  const Eigen::Vector3d c = R * X + t;
  if (c.z() <= 0) return false;
  const Eigen::Vector3d h = K * c;
  *px = h.head<2>() / h.z();
  *depth = c.z();
  return true;
}

Eigen::Vector3d DenseView::unproject(double x, double y, double depth) const {
  const Eigen::Vector3d c((x - K(0, 2)) / K(0, 0) * depth, (y - K(1, 2)) / K(1, 1) * depth, depth);
  return R.transpose() * (c - t);
}

std::vector<DenseView> denseViewsOf(const Reconstruction& rec) {
  std::vector<DenseView> out;
  for (const auto& [id, img] : rec.images) {
    if (!img.registered) continue;
    const Camera& cam = rec.cameras.at(img.camera_id);
    if (cam.model != CameraModel::Pinhole && cam.model != CameraModel::SimplePinhole)
      throw Error("image " + img.name, "dense views need undistorted pinhole cameras");
    DenseView v;
    v.image_id = id;
    v.name = img.name;
    v.width = cam.width;
    v.height = cam.height;
    v.K << cam.focalX(), 0, cam.cx(), 0, cam.focalY(), cam.cy(), 0, 0, 1;
    v.R = img.R();
    v.t = img.t;
    out.push_back(v);
  }
  return out;
}

}  // namespace parallax
