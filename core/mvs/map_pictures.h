#pragma once
// Pictures of a view's depth and normal maps, for people looking at what the dense stage saw:
// depth through a colour scale (near: red, far: blue), normals as colours, no estimate in black.
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "mvs/depth_map.h"

namespace parallax {

// The depth and normal map files of one photo in a dense workspace (the project's dense/), the
// geometric ones when they exist, else the photometric ones; empty paths when there are none.
struct DenseMapFiles {
  std::filesystem::path depth, normal;
  std::filesystem::path verdicts;  // why each pixel has a depth or none (PatchMatch's photometric pass)
};
DenseMapFiles denseMapFiles(const std::filesystem::path& dense_dir, const std::string& image_name);

struct MapPictureStats {
  double covered = 0;       // share of pixels with an estimate
  double near = 0, far = 0;  // the depths the colour scale spans (2nd and 98th percentiles)
};

// BGR pictures of the size of the map.
cv::Mat depthPicture(const DepthMap& depth, MapPictureStats* stats = nullptr);
// x to red, y (image down) to green, towards the camera to blue, each mapped from [-1, 1].
cv::Mat normalPicture(const NormalMap& normals, MapPictureStats* stats = nullptr);

// The verdicts (PixelVerdicts' codes: 0 matched, 1 flat, 2 dark, 3 noisy, 4 unmatched, 5 border,
// 6 outside) in colours: matched green, flat grey, too dark blue, too noisy orange, no match red,
// border black, outside the region or mask dark purple. shares[k]: the share of pixels with code k.
constexpr int kVerdictKinds = 7;
cv::Mat verdictPicture(const cv::Mat& verdicts, double shares[kVerdictKinds]);

}  // namespace parallax
