#pragma once
// The boundary to OpenCV's ximgproc (the stereo rig's weighted-least-squares disparity filter):
// libparallax_wls.so, opened with dlopen the first time the filter is asked for. ximgproc links
// OpenCV's image codecs and, through them, GDAL and about 120 more shared libraries, which every
// parallax-cli command loaded at start while linked in (see base/module_loader.h).
#include <string>

#include <opencv2/calib3d.hpp>

namespace parallax {

struct WlsApi {
  int abi;
  // Filters `left_disparity` (left-to-right SGBM, disparity x 16) with the right-to-left match of
  // the same matcher as its confidence check; "" on success, else what went wrong.
  std::string (*filter)(const cv::Ptr<cv::StereoSGBM>& matcher, const cv::Mat& left, const cv::Mat& right,
                        const cv::Mat& left_disparity, double lambda, double sigma, cv::Mat& filtered, cv::Mat& confidence);
};

constexpr int kWlsApiAbi = 1;
constexpr const char* kWlsModuleName = "libparallax_wls.so";

// Loaded on first use (thread-safe); throws Error naming the module when it is missing.
const WlsApi& wlsApi();

}  // namespace parallax
