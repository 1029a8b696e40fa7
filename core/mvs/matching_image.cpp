#include "mvs/matching_image.h"

#include <algorithm>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace parallax {

namespace {

// A photo whose 99.5th percentile is below this many grey levels is black, not dark: stretching
// it would only magnify its noise and compression.
constexpr float kBlackBelow = 3.0f;

// Grey levels 0..255 as floats, from an 8-bit photo (grey, BGR, BGRA) or a luminance already.
cv::Mat luminanceOf(const cv::Mat& photo) {
  if (photo.type() == CV_32F) return photo;
  cv::Mat grey;
  photo.convertTo(grey, CV_32F);
  if (grey.channels() == 3) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  else if (grey.channels() == 4) cv::cvtColor(grey, grey, cv::COLOR_BGRA2GRAY);
  return grey;
}

// The grey level below which `fraction` of the pixels lie, to a quarter of a level.
float percentileLevel(const cv::Mat& luminance, double fraction) {
  constexpr int kBins = 1024;
  std::vector<int> hist(kBins, 0);
  for (int y = 0; y < luminance.rows; ++y) {
    const float* p = luminance.ptr<float>(y);
    for (int x = 0; x < luminance.cols; ++x) ++hist[std::clamp(static_cast<int>(p[x] * 4.0f), 0, kBins - 1)];
  }
  const double total = static_cast<double>(luminance.total());
  double acc = 0;
  for (int b = 0; b < kBins; ++b) {
    acc += hist[b];
    if (acc >= fraction * total) return (b + 1) / 4.0f;
  }
  return 255.0f;
}

}  // namespace

float estimateNoise(const cv::Mat& grey, float level, int spacing) {
  const int d = std::max(1, spacing);
  if (grey.rows < 2 * d + 1 || grey.cols < 2 * d + 1) return 0.0f;
  // Immerkaer's mask with its taps `d` pixels apart: zero on any plane, 6 sigma standard deviation
  // on noise that is independent from one tap to the next.
  cv::Mat mask = cv::Mat::zeros(2 * d + 1, 2 * d + 1, CV_32F);
  const float taps[3][3] = {{1, -2, 1}, {-2, 4, -2}, {1, -2, 1}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) mask.at<float>(i * d, j * d) = taps[i][j];
  cv::Mat response, lo, hi;
  cv::filter2D(grey, response, CV_32F, mask, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  const cv::Mat box = cv::Mat::ones(2 * d + 1, 2 * d + 1, CV_8U);
  cv::erode(grey, lo, box);
  cv::dilate(grey, hi, box);
  std::vector<float> magnitudes;
  magnitudes.reserve(grey.total() / 2);
  const float black = 0.5f * level, saturated = 1.0f - 0.5f * level;
  for (int y = d; y + d < grey.rows; ++y) {
    const float* r = response.ptr<float>(y);
    const float* l = lo.ptr<float>(y);
    const float* h = hi.ptr<float>(y);
    for (int x = d; x + d < grey.cols; ++x)
      if (l[x] > black && h[x] < saturated) magnitudes.push_back(std::abs(r[x]));
  }
  if (magnitudes.size() < 64) return 0.0f;
  auto mid = magnitudes.begin() + magnitudes.size() / 2;
  std::nth_element(magnitudes.begin(), mid, magnitudes.end());
  // median |N(0, 36 s^2)| = 0.6745 * 6 s
  return *mid / (0.6745f * 6.0f);
}

MatchingImage matchingImage(const cv::Mat& photo, float smoothing, int noise_spacing) {
  const cv::Mat luminance = luminanceOf(photo);
  const float top = std::max(percentileLevel(luminance, 0.995), kBlackBelow);
  MatchingImage m;
  luminance.convertTo(m.grey, CV_32F, 1.0 / top);
  cv::min(m.grey, 1.0, m.grey);
  m.level = 1.0f / top;
  if (smoothing > 0) cv::GaussianBlur(m.grey, m.grey, cv::Size(), smoothing);
  if (noise_spacing > 0) m.noise = estimateNoise(m.grey, m.level, noise_spacing);
  return m;
}

}  // namespace parallax
