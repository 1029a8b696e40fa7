#pragma once
// Local features for matching: SIFT (with RootSIFT), ASIFT (affine-simulated SIFT) or AKAZE keypoints
// described by SIFT, so every detector yields 128-byte descriptors that COLMAP can read too.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/database.h"

namespace parallax {

enum class FeatureType { Sift, Asift, Akaze };

struct FeatureOptions {
  FeatureType type = FeatureType::Sift;
  int max_features = 8000;    // the strongest kept per photo
  int max_image_size = 1800;  // long side; larger images are downscaled for detection
  bool root_sift = true;      // descriptors compared as RootSIFT (Hellinger distance)
  double contrast_threshold = 0.02;  // SIFT's, on grey levels in [0, 1]: weaker extrema are dropped
  double edge_threshold = 10;        // SIFT's ratio of principal curvatures: edge-like extrema are dropped
  // Stretch the 1st..99th intensity percentiles to the full range first: SIFT's contrast threshold
  // is absolute, so dark or hazy photos otherwise yield almost no features.
  bool normalize_contrast = true;
  // A photo that gives fewer than 1/16 of max_features (at most 500) is searched again at a half,
  // then a quarter of contrast_threshold: faint textures have real features below it.
  bool adapt_contrast = true;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct ImageFeatures {
  std::vector<Keypoint> keypoints;  // in full-resolution pixel coordinates
  cv::Mat descriptors;              // N x 128, CV_8U
};

// Extracts features from a BGR or grey image. Thread-safe (creates its own detector). With a mask
// (CV_8U, the image's size), only features where it is non-zero are kept.
ImageFeatures extractFeatures(const cv::Mat& image, const FeatureOptions& options, const cv::Mat* mask = nullptr);

}  // namespace parallax
