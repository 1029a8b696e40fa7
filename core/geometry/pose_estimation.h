#pragma once
// Robust relative and absolute pose on normalised (undistorted, focal-divided) coordinates,
// with OpenCV's USAC estimators, and similarity alignment of point sets (Umeyama).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace parallax {

struct RelativePose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // camera 2 rotation (camera 1 = identity)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // unit length
  std::vector<char> inlier;                         // per correspondence
  int num_inliers = 0;
};

// Essential matrix with USAC + cheirality (recoverPose). threshold in normalised units.
bool estimateRelativePose(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                          double threshold, RelativePose* out);

struct AbsolutePose {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // world-to-camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  std::vector<char> inlier;
  int num_inliers = 0;
};

// PnP (P3P minimal + USAC, then Levenberg-Marquardt refinement on inliers). threshold normalised.
bool estimateAbsolutePose(const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector2d>& x,
                          double threshold, int seed, AbsolutePose* out);

// Similarity dst ~ s R src + t (least squares, Umeyama 1991). Needs >= 3 non-collinear points.
struct Similarity {
  double s = 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return s * R * p + t; }
};
Similarity estimateSimilarity(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst);

// Focal length self-calibration from fundamental matrices of one shared camera (known principal
// point, square pixels): the f for which K^T F K has two equal singular values (Mendonca-Cipolla).
// 0 when the minimum is not distinct (the cost as low at half or twice that focal length).
double estimateFocalFromFundamentals(const std::vector<Eigen::Matrix3d>& F, double cx, double cy, double f_min, double f_max);

}  // namespace parallax
