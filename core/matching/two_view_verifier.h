#pragma once
// Geometric verification of putative matches: F, E (when both cameras have a focal prior) and H,
// each robustly with OpenCV's USAC; decides COLMAP's two-view configuration.
#include <vector>

#include "camera/camera.h"
#include "io/database.h"

namespace parallax {

struct VerifyOptions {
  double max_error = 4.0;       // pixels
  double confidence = 0.999;    // RANSAC stops when an all-inlier sample was this likely drawn
  int max_iterations = 10000;   // RANSAC samples at most
  int min_inliers = 15;         // a pair with fewer geometric inliers is not verified
  double min_inlier_ratio = 0.25;  // nor one whose inliers are a smaller share of its matches
  double planar_ratio = 0.8;    // H inliers / F inliers above this: planar or panoramic
  unsigned seed = 0;            // RANSAC's sampling: the same seed, the same geometry
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

TwoViewGeometry verifyPair(const std::vector<Keypoint>& k1, const std::vector<Keypoint>& k2, const Camera& c1,
                           const Camera& c2, const std::vector<FeatureMatch>& matches, const VerifyOptions& opt);

}  // namespace parallax
