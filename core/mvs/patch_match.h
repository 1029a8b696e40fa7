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
  int window_radius = 5;        // px: the matching window is 2r + 1 pixels square
  int window_step = 2;          // px between the window's samples
  int iterations = 3;           // rounds of propagation and refinement
  float sigma_color = 0.2f;    // on intensities in [0, 1]
  float sigma_spatial = 5.0f;  // pixels
  int top_k = 3;               // source views whose costs are averaged (the best k)
  float max_cost = 0.5f;       // pixels whose aggregated cost stays above this are left empty (NCC below 0.5)
  float geom_weight = 0.3f;    // geometric pass: cost += weight * min(reprojection error, geom_max_error)
  float geom_max_error = 3.0f; // pixels
  unsigned seed = 1;            // random initial depths and normals: the same seed, the same maps
  // Run `iterations` rounds at half resolution first, then `fine_iterations` at full resolution.
  bool coarse_to_fine = true;
  int fine_iterations = 1;
  int coarse_min_size = 160;   // px: no coarse level when the half image would be smaller
  // The geometric pass starts from the photometric maps and tries this many neighbours: the 4
  // adjacent ones (a third cheaper than 8, as accurate), or 8.
  int geometric_neighbours = 4;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

// The smoothing (pixels, matchingImage) of the images PatchMatch compares: a Gaussian of about a
// third of the window's sampling step, so that the samples do not alias the texture between them
// (and a dark photo's coarse grey levels are averaged), without blurring away what they resolve.
float patchMatchSmoothing(const PatchMatchOptions& options);

struct PatchMatchSource {
  const DenseView* view = nullptr;
  const cv::Mat* grey = nullptr;     // CV_32F, [0, 1]
  const DepthMap* depth = nullptr;   // for the geometric pass, else null
};

struct PatchMatchProblem {
  const DenseView* ref = nullptr;
  const cv::Mat* ref_grey = nullptr;  // CV_32F, [0, 1]
  // The reference's pixel noise and one grey level of its photo, in ref_grey's units
  // (MatchingImage): windows whose texture is weaker than the noise are not matched.
  float ref_noise = 0, ref_level = 0;
  std::vector<PatchMatchSource> sources;
  double depth_min = 0, depth_max = 0;
  std::vector<Eigen::Vector3d> seed_points;  // world points to seed the initial depths (sparse points)
  // Start from these instead of random (the geometric pass starts from the photometric maps).
  const DepthMap* init_depth = nullptr;
  const NormalMap* init_normal = nullptr;
  bool geometric = false;
  bool want_verdicts = false;  // fill PatchMatchResult::verdicts and verdict_mask (a pass over every pixel)
  // CV_8U of the reference's size, or null: pixels at 0 get no depth and cost no work (outside the
  // region of interest, or masked out in the photo; mvs/view_mask.h).
  const cv::Mat* mask = nullptr;
};

// Why the pixels without a depth have none, so that a user who gets few points is told why.
struct PixelVerdicts {
  size_t pixels = 0;     // the whole photo
  size_t matched = 0;    // a depth within max_cost
  size_t flat = 0;       // window without texture (a plain wall, the sky)
  size_t dark = 0;       // window within a few grey levels of black: its texture is lost to the photo's quantisation
  size_t noisy = 0;      // window with texture, but weaker than the photo's noise
  size_t unmatched = 0;  // textured, but no source agreed (occluded, outside the sources, or not photo-consistent)
  size_t border = 0;     // too near the photo's edge for a window
  size_t outside = 0;    // outside the region of interest or the photo's mask (not looked at)
};

struct PatchMatchResult {
  DepthMap depth;
  NormalMap normal;
  std::vector<float> cost;
  PixelVerdicts verdicts;  // when asked for (PatchMatchProblem::want_verdicts)
  // Per pixel, when asked for: 0 matched, 1 flat, 2 dark,
  // 3 noisy, 4 unmatched, 5 border, 6 outside.
  cv::Mat verdict_mask;
};

PatchMatchResult runPatchMatch(const PatchMatchProblem& problem, const PatchMatchOptions& options, const Progress& progress);

}  // namespace parallax
