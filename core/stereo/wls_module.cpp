// libparallax_wls.so: the only code that includes ximgproc (see stereo/wls_api.h). Built as a
// module, not part of libparallax_core; its one exported symbol is parallaxWlsApi.
#include <opencv2/ximgproc/disparity_filter.hpp>

#include "stereo/wls_api.h"

namespace {

std::string filter(const cv::Ptr<cv::StereoSGBM>& matcher, const cv::Mat& left, const cv::Mat& right, const cv::Mat& left_disparity,
                   double lambda, double sigma, cv::Mat& filtered, cv::Mat& confidence) {
  try {
    auto right_matcher = cv::ximgproc::createRightMatcher(matcher);
    cv::Mat right_disparity;
    right_matcher->compute(right, left, right_disparity);
    auto wls = cv::ximgproc::createDisparityWLSFilter(matcher);
    wls->setLambda(lambda);
    wls->setSigmaColor(sigma);
    wls->filter(left_disparity, left, filtered, right_disparity);
    confidence = wls->getConfidenceMap();  // 0..255
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

const parallax::WlsApi kApi{parallax::kWlsApiAbi, &filter};

}  // namespace

extern "C" __attribute__((visibility("default"))) const parallax::WlsApi* parallaxWlsApi() { return &kApi; }
