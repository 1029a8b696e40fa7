#pragma once
// Undistortion to a pinhole model at the dense resolution: the model (cameras, poses, 2D points
// moved to the undistorted pixels, the same 3D points) and the images themselves.
#include <filesystem>

#include <opencv2/core.hpp>

#include "scene/reconstruction.h"

namespace parallax {

// One PINHOLE camera per registered image (camera id = image id), the image scaled so that its long
// side is at most max_image_size. Unregistered images are left out.
Reconstruction undistortedModel(const Reconstruction& rec, int max_image_size);

// Reads `in` (photo of camera `src`), writes it undistorted for camera `dst` to `out`, and its
// luminance to `luminance_out`, atomically. Throws Error naming the file when it cannot be read or
// written. The luminance is resampled in floating point (grey levels 0..255 with their fractions,
// a COLMAP array): a dark photo's few grey levels, averaged down to the dense resolution, keep the
// texture that rounding the smaller picture to 8 bits again would lose.
void undistortImage(const Camera& src, const Camera& dst, const std::filesystem::path& in, const std::filesystem::path& out,
                    const std::filesystem::path& luminance_out);

// A mask of the photo of camera `src` (CV_8U, its size) for camera `dst`, by nearest neighbour:
// the undistorted photo's pixels keep the mask's value where they came from (0 outside the photo).
cv::Mat undistortMask(const Camera& src, const Camera& dst, const cv::Mat& mask);

// Where the dense workspace keeps a view's luminance for matching.
std::filesystem::path luminancePath(const std::filesystem::path& workspace, const std::string& view);
// The luminance written by undistortImage (CV_32F, grey levels); throws Error naming the file.
cv::Mat readLuminance(const std::filesystem::path& path);

// An undistorted photo of the dense workspace (BGR); throws Error naming the file when unreadable.
cv::Mat readUndistortedPhoto(const std::filesystem::path& path);

}  // namespace parallax
