#pragma once
// Geometric verification of putative matches: F, E (when both cameras have a focal prior) and H,
// each robustly with OpenCV's USAC; decides COLMAP's two-view configuration.
#include <vector>

#include "camera/camera.h"
#include "io/database.h"

namespace parallax {

struct VerifyOptions {
  double max_error = 4.0;       // pixels
  double confidence = 0.999;
  int max_iterations = 10000;
  int min_inliers = 15;
  double min_inlier_ratio = 0.25;
  double planar_ratio = 0.8;    // H inliers / F inliers above this: planar or panoramic
  unsigned seed = 0;
};

TwoViewGeometry verifyPair(const std::vector<Keypoint>& k1, const std::vector<Keypoint>& k2, const Camera& c1,
                           const Camera& c2, const std::vector<FeatureMatch>& matches, const VerifyOptions& opt);

}  // namespace parallax
