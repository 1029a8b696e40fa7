#include "sfm/colorize.h"

#include <mutex>

#include "base/log.h"
#include "base/thread_pool.h"
#include "io/image_metadata.h"

namespace parallax {

void colorizePoints(Reconstruction& rec, const std::filesystem::path& image_dir, const Progress& progress) {
  const std::vector<int> ids = rec.registeredIds();
  std::unordered_map<int64_t, Eigen::Vector4d> acc;  // rgb sum + count
  for (const auto& [pid, p] : rec.points) acc[pid] = Eigen::Vector4d::Zero();
  std::mutex m;
  ThreadPool::global().parallelFor(ids.size(), [&](size_t k) {
    progress.check();
    const Image& img = rec.images.at(ids[k]);
    cv::Mat bgr;
    try {
      bgr = loadImageColor(image_dir / img.name);
    } catch (const std::exception& e) {
      logWarn("colours: ", e.what());
      return;
    }
    std::vector<std::pair<int64_t, Eigen::Vector3d>> local;
    for (size_t i = 0; i < img.points2d.size(); ++i) {
      const int64_t pid = img.point3d_ids[i];
      if (pid < 0) continue;
      const double x = img.points2d[i].x(), y = img.points2d[i].y();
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
      local.push_back({pid, c});
    }
    std::lock_guard<std::mutex> lock(m);
    for (const auto& [pid, c] : local) acc[pid] += Eigen::Vector4d(c.x(), c.y(), c.z(), 1.0);
    progress.report(static_cast<double>(k + 1) / ids.size(), "colouring points");
  });
  for (auto& [pid, p] : rec.points) {
    const Eigen::Vector4d& a = acc[pid];
    if (a.w() <= 0) continue;
    for (int c = 0; c < 3; ++c) p.color[c] = static_cast<uint8_t>(std::clamp(a[c] / a.w() + 0.5, 0.0, 255.0));
  }
}

}  // namespace parallax
