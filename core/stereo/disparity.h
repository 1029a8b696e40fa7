#pragma once
// Dense disparity for a rectified pair: OpenCV's semi-global matcher (StereoSGBM, 3-way mode, which
// uses every core), optionally followed by ximgproc's weighted-least-squares filter with the
// right-to-left match as a confidence check.
#include <opencv2/core.hpp>

namespace parallax {

struct DisparityOptions {
  int max_disparity = 128;   // searched range [0, max_disparity) px, a multiple of 16
  int block_size = 5;        // odd, matching block side in px
  int uniqueness = 10;       // % margin of the best cost over the second best
  int speckle_window = 100;  // px; blobs of disparity smaller than this are dropped (0: off)
  int speckle_range = 2;     // px of disparity variation inside one blob
  int max_lr_difference = 1; // px; left-right check (-1: off)
  bool wls = false;          // weighted-least-squares filtering (denser, smoother)
  double wls_lambda = 8000, wls_sigma = 1.5;
  double wls_min_confidence = 0.0;  // WLS: pixels whose confidence is below this share of the best are invalid (0: keep all)
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

// Throws Error naming the parameter (stereo-rig.max_disparity, stereo-rig.block_size) when invalid.

// left, right: 8-bit grey of one size. Returns CV_32F disparity in px, 0 where there is none.
cv::Mat computeDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& options);

}  // namespace parallax
