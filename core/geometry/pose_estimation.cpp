#include "geometry/pose_estimation.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace parallax {

bool estimateRelativePose(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                          double threshold, RelativePose* out) {
  if (x1.size() < 8) return false;
  std::vector<cv::Point2d> a, b;
  for (size_t i = 0; i < x1.size(); ++i) {
    a.emplace_back(x1[i].x(), x1[i].y());
    b.emplace_back(x2[i].x(), x2[i].y());
  }
  cv::Mat mask, E;
  try {
    E = cv::findEssentialMat(a, b, 1.0, cv::Point2d(0, 0), cv::USAC_ACCURATE, 0.9999, threshold, mask);
  } catch (const cv::Exception&) {
    return false;
  }
  if (E.empty() || E.rows < 3) return false;
  E = E.rowRange(0, 3).clone();
  cv::Mat R, t;
  const int good = cv::recoverPose(E, a, b, cv::Mat::eye(3, 3, CV_64F), R, t, mask);
  if (good < 8) return false;
  cv::cv2eigen(R, out->R);
  cv::cv2eigen(t, out->t);
  out->inlier.assign(x1.size(), 0);
  out->num_inliers = 0;
  for (size_t i = 0; i < x1.size(); ++i) {
    out->inlier[i] = mask.at<uchar>(static_cast<int>(i)) ? 1 : 0;
    out->num_inliers += out->inlier[i];
  }
  return true;
}

bool estimateAbsolutePose(const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector2d>& x,
                          double threshold, int seed, AbsolutePose* out) {
  if (X.size() < 6) return false;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < X.size(); ++i) {
    obj.emplace_back(X[i].x(), X[i].y(), X[i].z());
    img.emplace_back(x[i].x(), x[i].y());
  }
  cv::UsacParams p;
  p.confidence = 0.9999;
  p.maxIterations = 10000;
  p.threshold = threshold;
  p.loMethod = cv::LOCAL_OPTIM_SIGMA;
  p.score = cv::SCORE_METHOD_MSAC;
  p.sampler = cv::SAMPLING_UNIFORM;
  p.isParallel = false;
  p.randomGeneratorState = seed;
  cv::Mat rvec, tvec, inliers;
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  bool ok = false;
  try {
    ok = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, inliers, p);
  } catch (const cv::Exception&) {
    return false;
  }
  if (!ok || inliers.empty()) return false;
  out->inlier.assign(X.size(), 0);
  out->num_inliers = 0;
  std::vector<cv::Point3d> in_obj;
  std::vector<cv::Point2d> in_img;
  for (int i = 0; i < inliers.rows * inliers.cols; ++i) {
    const int k = inliers.at<int>(i);
    out->inlier[k] = 1;
    ++out->num_inliers;
    in_obj.push_back(obj[k]);
    in_img.push_back(img[k]);
  }
  if (out->num_inliers >= 6) cv::solvePnPRefineLM(in_obj, in_img, K, cv::noArray(), rvec, tvec);
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(tvec, out->t);
  out->q = Eigen::Quaterniond(Re).normalized();
  return true;
}

Similarity estimateSimilarity(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst) {
  Eigen::Matrix3Xd a(3, src.size()), b(3, dst.size());
  for (size_t i = 0; i < src.size(); ++i) {
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, true);
  Similarity s;
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  s.s = std::cbrt(sR.determinant());
  s.R = sR / s.s;
  s.t = T.topRightCorner<3, 1>();
  return s;
}

// How much higher the cost must be at half and at twice the focal length than at the minimum.
constexpr double kFocalDistinctness = 1.5;

double estimateFocalFromFundamentals(const std::vector<Eigen::Matrix3d>& F, double cx, double cy, double f_min, double f_max) {
  if (F.empty()) return 0;
  auto cost = [&](double f) {
    Eigen::Matrix3d K;
    K << f, 0, cx, 0, f, cy, 0, 0, 1;
    std::vector<double> c;
    for (const auto& Fi : F) {
      const Eigen::Matrix3d E = K.transpose() * Fi * K;
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(E);
      const auto s = svd.singularValues();
      if (s(0) <= 0) continue;
      c.push_back((s(0) - s(1)) / (s(0) + s(1)));
    }
    if (c.empty()) return 1e9;
    // Median over pairs resists the few fundamentals that are poorly conditioned.
    std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
    return c[c.size() / 2];
  };
  // Coarse log-spaced search, then golden-section refinement around the best sample.
  const int n = 200;
  double best_f = f_min, best_c = 1e18;
  for (int i = 0; i <= n; ++i) {
    const double f = f_min * std::pow(f_max / f_min, static_cast<double>(i) / n);
    const double c = cost(f);
    if (c < best_c) { best_c = c; best_f = f; }
  }
  // A minimum that is not distinct (the cost at half and at twice the focal length not clearly
  // higher) is no answer: cameras on a ring looking at one point, a critical configuration for
  // self-calibration, give a flat cost (measured: robovision 1.09x, the temple and the sample
  // below 1.2x, with minima at a half to a quarter of the true focal length).
  if (std::min(cost(best_f * 0.5), cost(best_f * 2.0)) < kFocalDistinctness * best_c) return 0;
  double lo = best_f / std::pow(f_max / f_min, 1.0 / n), hi = best_f * std::pow(f_max / f_min, 1.0 / n);
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  for (int it = 0; it < 40; ++it) {
    const double m1 = hi - g * (hi - lo), m2 = lo + g * (hi - lo);
    if (cost(m1) < cost(m2)) hi = m2; else lo = m1;
  }
  return 0.5 * (lo + hi);
}

}  // namespace parallax
