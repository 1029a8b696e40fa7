#pragma once
// PMVS's seed features: Harris corners and difference-of-Gaussian blobs, spread over the image by
// keeping the strongest few local maxima of each detector in every cell of a coarse grid, so that
// weakly textured regions still get seeds (Furukawa and Ponce: 32-pixel cells, 4 per cell).
#include <vector>

#include <opencv2/core.hpp>

namespace parallax {

struct SeedFeature {
  float x = 0, y = 0;
  int type = 0;  // 0 Harris, 1 DoG: features only match features of their own kind
};

struct SeedFeatureOptions {
  int cell = 32;          // pixels
  int per_cell = 4;       // strongest local maxima kept per detector and cell
  float min_harris = 1e-6f;  // on the [0, 1] grey image; weaker corners are noise
  float min_dog = 0.004f;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

// grey: CV_32F in [0, 1].
std::vector<SeedFeature> detectSeedFeatures(const cv::Mat& grey, const SeedFeatureOptions& options);

}  // namespace parallax
