#include "stereo/disparity.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "base/option_check.h"
#include "stereo/wls_api.h"

namespace parallax {

void DisparityOptions::check() const {
  requireThat(max_disparity > 0 && max_disparity % 16 == 0, "stereo-rig.max_disparity", "a positive multiple of 16", max_disparity);
  requireThat(block_size >= 1 && block_size % 2 == 1, "stereo-rig.block_size", "odd", block_size);
  requireBetween("stereo-rig.uniqueness", uniqueness, 0, 100);
  requireAtLeast("stereo-rig.speckle_window", speckle_window, 0);
  requireAtLeast("stereo-rig.speckle_range", speckle_range, 0);
  requireAtLeast("stereo-rig.max_lr_difference", max_lr_difference, -1);
  requirePositive("stereo-rig.wls_lambda", wls_lambda);
  requirePositive("stereo-rig.wls_sigma", wls_sigma);
  requireBetween("stereo-rig.wls_min_confidence", wls_min_confidence, 0, 1);
}

cv::Mat computeDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& o) {
  if (left.empty() || right.empty() || left.size() != right.size() || left.type() != CV_8UC1 || right.type() != CV_8UC1)
    throw Error("disparity", "needs two 8-bit grey images of one size");
  o.check();
  const int bs = o.block_size;
  // P1, P2: the usual smoothness penalties for one channel (8 and 32 per block pixel).
  auto sgbm = cv::StereoSGBM::create(0, o.max_disparity, bs, 8 * bs * bs, 32 * bs * bs, o.max_lr_difference, 63, o.uniqueness,
                                     o.speckle_window, o.speckle_range, cv::StereoSGBM::MODE_SGBM_3WAY);
  // OpenCV leaves the first max_disparity columns without disparity; padding both images on the
  // left by that much (edge pixels repeated) gives those columns one (cut off again below).
  const int pad = o.max_disparity;
  cv::Mat padded_left, padded_right;
  cv::copyMakeBorder(left, padded_left, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  cv::copyMakeBorder(right, padded_right, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  const cv::Rect inside(pad, 0, left.cols, left.rows);
  cv::Mat fixed;  // disparity * 16, -16 where there is none
  sgbm->compute(padded_left, padded_right, fixed);
  cv::Mat disparity;
  if (!o.wls) {
    fixed(inside).convertTo(disparity, CV_32F, 1.0 / 16.0);
  } else {
    cv::Mat filtered, confidence;
    if (const std::string e = wlsApi().filter(sgbm, padded_left, padded_right, fixed, o.wls_lambda, o.wls_sigma, filtered, confidence);
        !e.empty())
      throw Error("disparity filter (weighted least squares)", e);
    filtered(inside).convertTo(disparity, CV_32F, 1.0 / 16.0);
    if (!confidence.empty() && o.wls_min_confidence > 0) disparity.setTo(0, confidence(inside) < o.wls_min_confidence * 255.0);
  }
  cv::threshold(disparity, disparity, 0, 0, cv::THRESH_TOZERO);
  return disparity;
}

}  // namespace parallax
