#include "eval/disparity_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/image_codec.h"
#include "stereo/disparity.h"

#include "base/error.h"

namespace parallax {

cv::Mat readGroundTruthDisparity(const std::filesystem::path& path, double scale) {
  const cv::Mat raw = readImage(path, ImageMode::Grey);
  cv::Mat d;
  raw.convertTo(d, CV_32F, 1.0 / scale);
  return d;
}

nlohmann::json DisparityEvaluation::toJson() const {
  return {{"pixels", pixels}, {"bad", bad}, {"missing", missing}, {"bad_percent", bad_percent()},
          {"density_percent", density_percent()}, {"bad_percent_of_matched", bad_percent_of_matched()}};
}

DisparityEvaluation evaluateDisparity(const cv::Mat& disparity, const cv::Mat& gt_left, const cv::Mat& gt_right, double threshold) {
  if (disparity.size() != gt_left.size() || gt_right.size() != gt_left.size() || disparity.type() != CV_32F)
    throw Error("disparity evaluation", "the disparity and both ground-truth maps must have one size (CV_32F)");
  DisparityEvaluation e;
  for (int y = 0; y < gt_left.rows; ++y)
    for (int x = 0; x < gt_left.cols; ++x) {
      const float g = gt_left.at<float>(y, x);
      if (g <= 0) continue;
      const int xr = static_cast<int>(std::lround(x - g));
      if (xr < 0 || std::abs(gt_right.at<float>(y, xr) - g) > 1.0f) continue;  // occluded in the right view
      ++e.pixels;
      const float d = disparity.at<float>(y, x);
      if (d <= 0) ++e.missing, ++e.bad;
      else if (std::abs(d - g) > threshold) ++e.bad;
    }
  return e;
}

DepthAgreement cloudDepthAgreement(const PointCloud& cloud, const StereoSequence& seq, const StereoFrame& f, const DisparityOptions& o) {
  const cv::Mat l = readImage(seq.left_dir / f.left, ImageMode::Grey);
  const cv::Mat r = readImage(seq.right_dir / f.right, ImageMode::Grey);
  const cv::Mat d = computeDisparity(l, r, o);
  cv::Mat zbuf(d.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  for (const auto& p : cloud.xyz) {
    const Eigen::Vector3d h = f.R * p.cast<double>() + f.t;
    if (h.z() <= 0.5) continue;
    const int x = static_cast<int>(std::lround(seq.rig.fx * h.x() / h.z() + seq.rig.cx));
    const int y = static_cast<int>(std::lround(seq.rig.fy * h.y() / h.z() + seq.rig.cy));
    if (x < 0 || y < 0 || x >= d.cols || y >= d.rows) continue;
    float& z = zbuf.at<float>(y, x);
    z = std::min(z, static_cast<float>(h.z()));
  }
  std::vector<double> rel;
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) {
      const float z = zbuf.at<float>(y, x), disp = d.at<float>(y, x);
      if (!std::isfinite(z) || disp <= 0) continue;
      const double zd = seq.rig.fx * seq.rig.baseline / disp;
      rel.push_back(std::abs(z - zd) / zd);
    }
  DepthAgreement a;
  a.pixels = static_cast<long>(rel.size());
  if (!rel.empty()) {
    std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
    a.median_relative = rel[rel.size() / 2];
  }
  return a;
}

}  // namespace parallax
