#pragma once
// PatchMatch multi-view stereo for one reference view: a depth and a normal per pixel.
//  - cost: 1 - NCC over a window sampled every `window_step` pixels, weighted bilaterally (colour
//    and distance from the centre), against each source view through the plane-induced homography;
//    the costs of the best `top_k` sources are averaged (robust to occlusion);
//  - random initialisation in inverse depth, seeded by the sparse points' depths;
//  - red-black checkerboard propagation (each pixel tries the hypotheses of 8 neighbours of the
//    other colour) followed by a refinement with random and perturbed hypotheses, in parallel rows;
//  - optional geometric term: the forward-backward reprojection error against the sources' depth
//    maps (the geometric-consistency pass).
// Deterministic: the same inputs and seed give the same maps, whatever the number of threads.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "base/progress.h"
#include "mvs/depth_map.h"
#include "mvs/dense_view.h"

namespace parallax {

struct PatchMatchOptions {
  int window_radius = 5;
  int window_step = 2;
  int iterations = 3;
  float sigma_color = 0.2f;    // on intensities in [0, 1]
  float sigma_spatial = 5.0f;  // pixels
  int top_k = 3;
  float max_cost = 0.5f;       // pixels whose aggregated cost stays above this are left empty (NCC below 0.5)
  float geom_weight = 0.3f;    // geometric pass: cost += weight * min(reprojection error, geom_max_error)
  float geom_max_error = 3.0f; // pixels
  unsigned seed = 1;
  // Run `iterations` rounds at half resolution first, then `fine_iterations` at full resolution.
  bool coarse_to_fine = true;
  int fine_iterations = 1;
  int coarse_min_size = 160;
  // The geometric pass starts from the photometric maps and tries this many neighbours: the 4
  // adjacent ones (a third cheaper than 8, measured F at 1 mm on robovision 0.89 either way), or 8.
  int geometric_neighbours = 4;  // px: no coarse level when the half image would be smaller
};

struct PatchMatchSource {
  const DenseView* view = nullptr;
  const cv::Mat* grey = nullptr;     // CV_32F, [0, 1]
  const DepthMap* depth = nullptr;   // for the geometric pass, else null
};

struct PatchMatchProblem {
  const DenseView* ref = nullptr;
  const cv::Mat* ref_grey = nullptr;  // CV_32F, [0, 1]
  std::vector<PatchMatchSource> sources;
  double depth_min = 0, depth_max = 0;
  std::vector<Eigen::Vector3d> seed_points;  // world points to seed the initial depths (sparse points)
  // Start from these instead of random (the geometric pass starts from the photometric maps).
  const DepthMap* init_depth = nullptr;
  const NormalMap* init_normal = nullptr;
  bool geometric = false;
};

struct PatchMatchResult {
  DepthMap depth;
  NormalMap normal;
  std::vector<float> cost;
};

PatchMatchResult runPatchMatch(const PatchMatchProblem& problem, const PatchMatchOptions& options, const Progress& progress);

// Grey image in [0, 1] for matching: luminance, stretched so the 99.5th percentile maps to 1
// (dark photos match as well as bright ones).
cv::Mat matchingImage(const cv::Mat& bgr);

}  // namespace parallax
