#pragma once
// Bundle adjustment with Ceres: reprojection error of every observation, robust (Cauchy) loss,
// poses as angle-axis + translation, RADIAL intrinsics (f, cx, cy, k1, k2) shared per camera.
#include <set>

#include "scene/reconstruction.h"

namespace parallax {

struct BundleOptions {
  bool refine_focal = true;
  bool refine_principal_point = false;
  bool refine_distortion = true;  // k1 and k2
  bool refine_k2 = true;          // with refine_distortion; false keeps k2 fixed
  double loss_scale = 1.0;  // pixels
  int max_iterations = 100;
  double function_tolerance = 1e-6;  // stop when an iteration lowers the cost by less than this share
  // One thread for small problems: Ceres's threaded evaluation and Schur elimination sum in
  // varying order (results differ in the last bits from run to run) and are no faster there.
  // Problems with more than threads_above_images adjusted images use every thread of the pool
  // (one thread is too slow there), and are then reproducible only to those last bits.
  int num_threads = 1;      // 0 = the global pool's size
  int threads_above_images = 100;
  int iterative_above_images = 100;  // adjusted images above which the linear solver is iterative
  bool fix_gauge = true;    // hold the first image and one translation coordinate of the second
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct BundleSummary {
  bool converged = false;
  int residuals = 0;
  int iterations = 0;
};

// Optimises the poses of variable_images and the points they see; constant_images contribute their
// observations of those points with fixed poses. Empty variable_images = every registered image.
BundleSummary bundleAdjust(Reconstruction& rec, const BundleOptions& options,
                           const std::set<int>& variable_images = {}, const std::set<int>& constant_images = {});

}  // namespace parallax
