#include "sfm/colorize.h"

#include <algorithm>
#include <cmath>

#include "base/log.h"
#include "io/image_metadata.h"

namespace parallax {

KeypointColourSampler::KeypointColourSampler(std::filesystem::path image_dir, std::vector<PhotoKeypoints> photos)
    : dir_(std::move(image_dir)), photos_(std::move(photos)), thread_([this] { sample(); }) {}

KeypointColourSampler::~KeypointColourSampler() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

const std::map<int, std::vector<Eigen::Vector3f>>& KeypointColourSampler::colours() {
  if (thread_.joinable()) thread_.join();
  return colours_;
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
    std::vector<Eigen::Vector3f>& out = colours_[photo.image_id];
    out.assign(photo.points->size(), Eigen::Vector3f::Constant(-1.0f));  // -1: outside the picture
    for (size_t i = 0; i < photo.points->size(); ++i) {
      const double x = (*photo.points)[i].x(), y = (*photo.points)[i].y();
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= bgr.cols || y0 + 1 >= bgr.rows) continue;
      const double fx = x - x0, fy = y - y0;
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const cv::Vec3b v = bgr.at<cv::Vec3b>(y0 + dy, x0 + dx);
          const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
          c += w * Eigen::Vector3d(v[2], v[1], v[0]);
        }
      out[i] = c.cast<float>();
    }
  }
}

void colorizePoints(Reconstruction& rec, const std::map<int, std::vector<Eigen::Vector3f>>& keypoint_colours) {
  std::unordered_map<int64_t, Eigen::Vector4d> acc;  // rgb sum + count
  for (const int id : rec.registeredIds()) {
    const auto it = keypoint_colours.find(id);
    if (it == keypoint_colours.end()) continue;
    const Image& img = rec.images.at(id);
    for (size_t i = 0; i < img.point3d_ids.size() && i < it->second.size(); ++i) {
      const int64_t pid = img.point3d_ids[i];
      const Eigen::Vector3f& c = it->second[i];
      if (pid < 0 || c.x() < 0) continue;
      auto [a, fresh] = acc.try_emplace(pid, Eigen::Vector4d::Zero());  // (Eigen's default leaves it unset)
      a->second += Eigen::Vector4d(c.x(), c.y(), c.z(), 1.0);
    }
  }
  for (auto& [pid, p] : rec.points) {
    const auto it = acc.find(pid);
    if (it == acc.end() || it->second.w() <= 0) continue;
    for (int c = 0; c < 3; ++c) p.color[c] = static_cast<uint8_t>(std::clamp(it->second[c] / it->second.w() + 0.5, 0.0, 255.0));
  }
}

}  // namespace parallax
