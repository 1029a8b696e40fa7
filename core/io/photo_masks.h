#pragma once
// Per-photo masks given by the user: a folder of PNGs, white where the photo shows what should be
// reconstructed, black where it does not (a turntable, a hand, the background). Named as COLMAP
// names them, IMAGE.EXT.png (photo.jpg -> photo.jpg.png), or IMAGE.png (photo.jpg -> photo.png).
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace parallax {

// The mask of the photo `image_name` in `dir`, or an empty path when there is none.
std::filesystem::path findPhotoMask(const std::filesystem::path& dir, const std::string& image_name);

// The mask as 0 / 255 (CV_8U), the photo's size. Throws Error naming the file when it cannot be
// read or is not the photo's size; grey levels are split at the middle, and `warning` (when given)
// says so where more than 1 % of the pixels were neither black nor white.
cv::Mat readPhotoMask(const std::filesystem::path& path, int width, int height, std::string* warning = nullptr);

}  // namespace parallax
