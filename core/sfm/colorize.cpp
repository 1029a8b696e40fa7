#include "sfm/colorize.h"

#include <algorithm>
#include <cmath>

#include "base/log.h"
#include "io/image_metadata.h"

namespace parallax {

KeypointColour keypointColour(const cv::Mat& bgr, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= bgr.cols || y0 + 1 >= bgr.rows) return {};
  const double fx = x - x0, fy = y - y0;
  double c[3] = {0, 0, 0};
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const cv::Vec3b v = bgr.at<cv::Vec3b>(y0 + dy, x0 + dx);
      const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
      for (int k = 0; k < 3; ++k) c[k] += w * v[2 - k];
    }
  const auto byte = [](double v) { return static_cast<uint8_t>(std::clamp(v + 0.5, 0.0, 255.0)); };
  return {byte(c[0]), byte(c[1]), byte(c[2]), 1};
}

std::vector<KeypointColour> keypointColours(const cv::Mat& bgr, const std::vector<Keypoint>& keypoints) {
  std::vector<KeypointColour> out(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) out[i] = keypointColour(bgr, keypoints[i].x, keypoints[i].y);
  return out;
}

KeypointColourSampler::KeypointColourSampler(std::filesystem::path image_dir, std::vector<PhotoKeypoints> photos)
    : dir_(std::move(image_dir)), photos_(std::move(photos)), thread_([this] { sample(); }) {}

KeypointColourSampler::~KeypointColourSampler() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::map<int, std::vector<KeypointColour>> KeypointColourSampler::takeColours() {
  if (thread_.joinable()) thread_.join();
  return std::move(colours_);
}

void KeypointColourSampler::sample() {
  for (const PhotoKeypoints& photo : photos_) {
    if (stop_) return;
    cv::Mat bgr;
    try {
      bgr = loadImageColor(dir_ / photo.name);
    } catch (const std::exception& e) {
      logWarn("colours: ", e.what());
      continue;
    }
    std::vector<KeypointColour>& out = colours_[photo.image_id];
    out.resize(photo.points->size());
    for (size_t i = 0; i < photo.points->size(); ++i) out[i] = keypointColour(bgr, (*photo.points)[i].x(), (*photo.points)[i].y());
  }
}

void colorizePoints(Reconstruction& rec, const std::map<int, std::vector<KeypointColour>>& keypoint_colours) {
  std::unordered_map<int64_t, Eigen::Vector4d> acc;  // rgb sum + count
  for (const int id : rec.registeredIds()) {
    const auto it = keypoint_colours.find(id);
    if (it == keypoint_colours.end()) continue;
    const Image& img = rec.images.at(id);
    for (size_t i = 0; i < img.point3d_ids.size() && i < it->second.size(); ++i) {
      const int64_t pid = img.point3d_ids[i];
      const KeypointColour& c = it->second[i];
      if (pid < 0 || !c.valid) continue;
      auto [a, fresh] = acc.try_emplace(pid, Eigen::Vector4d::Zero());  // (Eigen's default leaves it unset)
      a->second += Eigen::Vector4d(c.r, c.g, c.b, 1.0);
    }
  }
  for (auto& [pid, p] : rec.points) {
    const auto it = acc.find(pid);
    if (it == acc.end() || it->second.w() <= 0) continue;
    for (int c = 0; c < 3; ++c) p.color[c] = static_cast<uint8_t>(std::clamp(it->second[c] / it->second.w() + 0.5, 0.0, 255.0));
  }
}

}  // namespace parallax
