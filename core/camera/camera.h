#pragma once
// Camera intrinsics. Pixel convention inside Parallax is OpenCV's: the centre of the top-left pixel is
// (0, 0). COLMAP's files put it at (0.5, 0.5); io/ converts at the boundary.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace parallax {

// COLMAP's files put the top-left pixel's centre at (0.5, 0.5); add this when writing for COLMAP.
constexpr double kColmapPixelShift = 0.5;

// Ids follow COLMAP's camera model numbering.
enum class CameraModel : int { SimplePinhole = 0, Pinhole = 1, SimpleRadial = 2, Radial = 3, OpenCV = 4 };

std::string cameraModelName(CameraModel m);
CameraModel cameraModelFromName(const std::string& name);  // throws on unknown
int cameraModelParamCount(CameraModel m);

struct Camera {
  int camera_id = -1;
  CameraModel model = CameraModel::Radial;
  int width = 0, height = 0;
  std::vector<double> params;  // COLMAP order for the model
  bool has_prior_focal = false;

  static Camera makeRadial(int width, int height, double focal);  // f, cx, cy, k1=0, k2=0

  double focalX() const;
  double focalY() const;
  double cx() const;
  double cy() const;
  // Moves the principal point by d pixels in x and y (+kColmapPixelShift: to COLMAP's convention).
  void shiftPrincipalPoint(double d);
  // Normalised image plane (z = 1) -> pixel, applying distortion.
  Eigen::Vector2d project(const Eigen::Vector2d& normalized) const;
  // Pixel -> normalised image plane, removing distortion (fixed-point iterations).
  Eigen::Vector2d unproject(const Eigen::Vector2d& pixel) const;
  // Converts this camera to the RADIAL model (f, cx, cy, k1, k2), keeping what it can.
  Camera asRadial() const;
};

}  // namespace parallax
