#include "mvs/undistort.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "io/image_codec.h"
#include "mvs/depth_map.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {
Camera pinholeFor(const Camera& c, int max_size) {
  const double s = std::min(1.0, static_cast<double>(max_size) / std::max(c.width, c.height));
  Camera p;
  p.model = CameraModel::Pinhole;
  p.width = std::max(1, static_cast<int>(std::lround(c.width * s)));
  p.height = std::max(1, static_cast<int>(std::lround(c.height * s)));
  const double sx = static_cast<double>(p.width) / c.width, sy = static_cast<double>(p.height) / c.height;
  // Pixel centres: x' + 0.5 = (x + 0.5) * s.
  p.params = {c.focalX() * sx, c.focalY() * sy, (c.cx() + 0.5) * sx - 0.5, (c.cy() + 0.5) * sy - 0.5};
  return p;
}
// Where each pixel of the undistorted image comes from in the photo.
void undistortionMaps(const Camera& src, const Camera& dst, cv::Mat* mx, cv::Mat* my) {
  mx->create(dst.height, dst.width, CV_32F);
  my->create(dst.height, dst.width, CV_32F);
  for (int y = 0; y < dst.height; ++y)
    for (int x = 0; x < dst.width; ++x) {
      const Eigen::Vector2d n((x - dst.cx()) / dst.focalX(), (y - dst.cy()) / dst.focalY());
      const Eigen::Vector2d p = src.project(n);
      mx->at<float>(y, x) = static_cast<float>(p.x());
      my->at<float>(y, x) = static_cast<float>(p.y());
    }
}

}  // namespace

cv::Mat undistortMask(const Camera& src, const Camera& dst, const cv::Mat& mask) {
  cv::Mat mx, my, out, kept = mask;
  undistortionMaps(src, dst, &mx, &my);
  // Downscaled, a pixel covers several of the photo's: it is kept only where all of them are.
  const double s = static_cast<double>(dst.width) / src.width;
  if (s < 1) {
    const int r = static_cast<int>(std::ceil(0.5 / s));
    cv::erode(mask, kept, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1)));
  }
  cv::remap(kept, out, mx, my, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

Reconstruction undistortedModel(const Reconstruction& rec, int max_size) {
  Reconstruction out;
  for (const auto& [id, img] : rec.images) {
    if (!img.registered) continue;
    const Camera& src = rec.cameras.at(img.camera_id);
    Camera dst = pinholeFor(src, max_size);
    dst.camera_id = id;
    out.cameras[id] = dst;
    Image im = img;
    im.camera_id = id;
    for (auto& p : im.points2d) {
      const Eigen::Vector2d n = src.unproject(p);
      p = dst.project(n);
    }
    out.images[id] = im;
  }
  out.points = rec.points;
  return out;
}

void undistortImage(const Camera& src, const Camera& dst, const fs::path& in, const fs::path& out, const fs::path& luminance_out) {
  cv::Mat img = readImage(in, ImageMode::Colour);  // upright, as the features and the camera saw it
  if (img.cols != src.width || img.rows != src.height)
    throw Error(in.string(), "is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ", its camera expects " +
                                 std::to_string(src.width) + "x" + std::to_string(src.height));
  cv::Mat mx, my;
  undistortionMaps(src, dst, &mx, &my);
  cv::Mat luminance;
  img.convertTo(luminance, CV_32F);
  cv::cvtColor(luminance, luminance, cv::COLOR_BGR2GRAY);
  // Area averaging before a strong downscale keeps the texture from aliasing.
  const double s = static_cast<double>(dst.width) / src.width;
  if (s < 0.75) {
    const double sigma = 0.5 / s * 0.6;
    cv::Mat blurred;
    cv::GaussianBlur(img, blurred, cv::Size(0, 0), sigma);
    img = blurred;
    cv::GaussianBlur(luminance, luminance, cv::Size(0, 0), sigma);
  }
  cv::Mat und, und_luminance;
  cv::remap(img, und, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(luminance, und_luminance, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  ensureWritableDir(out.parent_path());
  ensureWritableDir(luminance_out.parent_path());
  const std::string ext = out.extension().string();
  const fs::path tmp = out.parent_path() / ("." + out.stem().string() + ".tmp" + ext);
  writeImage(tmp, und, 97);
  std::vector<float> values(und_luminance.begin<float>(), und_luminance.end<float>());
  writeColmapArray(luminance_out, und_luminance.cols, und_luminance.rows, 1, values);
  commitAtomic(tmp, out);
}

fs::path luminancePath(const fs::path& workspace, const std::string& view) {
  return workspace / "stereo" / "luminance" / (view + ".bin");
}

cv::Mat readLuminance(const fs::path& path) {
  int w = 0, h = 0, channels = 0;
  std::vector<float> v = readColmapArray(path, &w, &h, &channels);
  if (channels != 1) throw Error(path.string(), "is not a one-channel luminance array");
  return cv::Mat(h, w, CV_32F, v.data()).clone();
}

cv::Mat readUndistortedPhoto(const std::filesystem::path& p) {
  return readImage(p, ImageMode::Colour);
}

}  // namespace parallax
