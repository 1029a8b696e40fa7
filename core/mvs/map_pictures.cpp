#include "mvs/map_pictures.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace parallax {

namespace fs = std::filesystem;

DenseMapFiles denseMapFiles(const fs::path& dense_dir, const std::string& image_name) {
  DenseMapFiles files;
  for (const char* kind : {"geometric", "photometric"}) {
    const fs::path d = dense_dir / "stereo" / "depth_maps" / (image_name + "." + kind + ".bin");
    const fs::path n = dense_dir / "stereo" / "normal_maps" / (image_name + "." + kind + ".bin");
    if (files.depth.empty() && fs::exists(d)) files.depth = d;
    if (files.normal.empty() && fs::exists(n)) files.normal = n;
  }
  const fs::path v = dense_dir / "stereo" / "verdicts" / (image_name + ".png");
  if (fs::exists(v)) files.verdicts = v;
  return files;
}

cv::Mat depthPicture(const DepthMap& d, MapPictureStats* stats) {
  std::vector<float> valid;
  valid.reserve(d.depth.size());
  for (float z : d.depth)
    if (z > 0) valid.push_back(z);
  MapPictureStats s;
  s.covered = d.depth.empty() ? 0 : double(valid.size()) / d.depth.size();
  cv::Mat out(d.height, d.width, CV_8UC3, cv::Scalar(0, 0, 0));
  if (!valid.empty()) {
    // Percentiles, so a few stray depths do not wash the scale out.
    auto pct = [&](double q) {
      const size_t k = std::min(valid.size() - 1, size_t(q * (valid.size() - 1)));
      std::nth_element(valid.begin(), valid.begin() + long(k), valid.end());
      return valid[k];
    };
    s.near = pct(0.02);
    s.far = pct(0.98);
    const double span = std::max(1e-12, s.far - s.near);
    cv::Mat grey(d.height, d.width, CV_8UC1, cv::Scalar(0));
    for (int y = 0; y < d.height; ++y)
      for (int x = 0; x < d.width; ++x) {
        const float z = d.at(x, y);
        if (z > 0) grey.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(255.0 * (1.0 - std::clamp((z - s.near) / span, 0.0, 1.0)));
      }
    cv::applyColorMap(grey, out, cv::COLORMAP_TURBO);
    for (int y = 0; y < d.height; ++y)
      for (int x = 0; x < d.width; ++x)
        if (!(d.at(x, y) > 0)) out.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
  }
  if (stats) *stats = s;
  return out;
}

cv::Mat normalPicture(const NormalMap& n, MapPictureStats* stats) {
  cv::Mat out(n.height, n.width, CV_8UC3, cv::Scalar(0, 0, 0));
  size_t covered = 0;
  auto channel = [](float v) { return cv::saturate_cast<uint8_t>(127.5 * (std::clamp(v, -1.0f, 1.0f) + 1.0f)); };
  for (int y = 0; y < n.height; ++y)
    for (int x = 0; x < n.width; ++x) {
      const float* v = n.at(x, y);
      if (v[0] == 0 && v[1] == 0 && v[2] == 0) continue;
      ++covered;
      // Normals face the camera (negative z in the camera frame): towards the viewer is blue.
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(channel(-v[2]), channel(v[1]), channel(v[0]));
    }
  if (stats) {
    stats->covered = n.normal.empty() ? 0 : double(covered) / (n.normal.size() / 3);
    stats->near = stats->far = 0;
  }
  return out;
}

cv::Mat verdictPicture(const cv::Mat& verdicts, double shares[kVerdictKinds]) {
  static const cv::Vec3b kColours[kVerdictKinds] = {{60, 180, 60}, {128, 128, 128}, {160, 60, 30}, {0, 140, 255},
                                                    {40, 40, 200},  {0, 0, 0},       {70, 30, 60}};
  cv::Mat out(verdicts.rows, verdicts.cols, CV_8UC3, cv::Scalar(0, 0, 0));
  size_t counts[kVerdictKinds] = {};
  for (int y = 0; y < verdicts.rows; ++y)
    for (int x = 0; x < verdicts.cols; ++x) {
      int k = verdicts.at<uint8_t>(y, x);
      if (k >= kVerdictKinds) k = 5;  // an unknown code reads as no information
      ++counts[k];
      out.at<cv::Vec3b>(y, x) = kColours[k];
    }
  const double n = std::max<double>(1.0, static_cast<double>(verdicts.total()));
  for (int k = 0; k < kVerdictKinds; ++k) shares[k] = counts[k] / n;
  return out;
}

}  // namespace parallax
