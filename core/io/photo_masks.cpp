#include "io/photo_masks.h"

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "io/image_codec.h"

namespace parallax {

namespace fs = std::filesystem;

fs::path findPhotoMask(const fs::path& dir, const std::string& image_name) {
  const fs::path colmap_style = dir / (image_name + ".png");
  if (fs::exists(colmap_style)) return colmap_style;
  fs::path stem_style = dir / image_name;
  stem_style.replace_extension(".png");
  if (fs::exists(stem_style)) return stem_style;
  return {};
}

cv::Mat readPhotoMask(const fs::path& path, int width, int height, std::string* warning) {
  const cv::Mat grey = readImage(path, ImageMode::Grey);
  if (grey.cols != width || grey.rows != height)
    throw Error(path.string(), "is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) + ", its photo " + std::to_string(width) +
                                   "x" + std::to_string(height) + " (a mask must be the photo's size)");
  cv::Mat middle;
  cv::inRange(grey, cv::Scalar(16), cv::Scalar(239), middle);
  const double grey_share = static_cast<double>(cv::countNonZero(middle)) / std::max<size_t>(1, grey.total());
  if (warning)
    *warning = grey_share > 0.01 ? path.string() + ": " + std::to_string(static_cast<int>(100 * grey_share + 0.5)) +
                                       " % of it is grey, neither black nor white (split at the middle grey)"
                                 : std::string();
  return grey >= 128;
}

}  // namespace parallax
