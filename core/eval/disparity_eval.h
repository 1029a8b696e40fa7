#pragma once
// Disparity maps against ground truth (Middlebury stereo: Scharstein and Szeliski 2003).
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "scene/point_cloud.h"
#include "stereo/stereo_fusion.h"

namespace parallax {

// A ground-truth disparity image (e.g. disp2.pgm): pixel value / scale (Middlebury 2003: 4), 0 = unknown.
// Throws Error naming the file.
cv::Mat readGroundTruthDisparity(const std::filesystem::path& path, double scale = 4.0);

struct DisparityEvaluation {
  long pixels = 0;          // non-occluded pixels with ground truth
  long bad = 0;             // of those, off by more than the threshold or without a disparity
  long missing = 0;         // of those, without a disparity
  double bad_percent() const { return pixels ? 100.0 * bad / pixels : 100.0; }
  double density_percent() const { return pixels ? 100.0 * (pixels - missing) / pixels : 0.0; }
  // Bad share among the pixels that have a disparity.
  double bad_percent_of_matched() const { return pixels > missing ? 100.0 * (bad - missing) / (pixels - missing) : 100.0; }
  nlohmann::json toJson() const;
};

// Non-occluded: the left ground truth lands on a right ground truth within 1 px of it (left-right
// consistency of the two ground-truth maps). disparity: CV_32F, 0 where there is none.
DisparityEvaluation evaluateDisparity(const cv::Mat& disparity, const cv::Mat& gt_left, const cv::Mat& gt_right, double threshold = 1.0);

// A cloud drawn into a stereo frame (nearest point per pixel) against the frame's own stereo depth.
struct DepthAgreement {
  long pixels = 0;               // pixels where the cloud and the frame's disparity both give a depth
  double median_relative = 1.0;  // median |z_cloud - z_stereo| / z_stereo
};
DepthAgreement cloudDepthAgreement(const PointCloud& cloud, const StereoSequence& seq, const StereoFrame& frame, const DisparityOptions& o);

}  // namespace parallax
