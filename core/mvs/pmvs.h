#pragma once
// Patch-based multi-view stereo after Furukawa and Ponce (PMVS): seed patches from Harris and DoG
// features matched along epipolar lines, then rounds of expansion into empty neighbouring image
// cells and filtering (visibility consistency, visibility count, quasi-regularity).
// Two options follow the improved PMVS for outdoor gardens (../shared/papers/000): seed candidates
// tried in order of their straight-line distance from the reference camera instead of their depth
// along its optical axis, and patch normals corrected from the plane through neighbouring patches.
// A third adds the sparse model's points as seeds where the features find none (weak texture).
// Deterministic: the same inputs give the same patches, whatever the number of threads (the work
// runs in parallel batches whose results are committed in a fixed order).
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "base/progress.h"
#include "mvs/dense_view.h"
#include "mvs/pmvs_features.h"
#include "mvs/pmvs_patch.h"
#include "scene/point_cloud.h"

namespace parallax {

enum class SeedOrder { Depth, Distance };

struct PmvsOptions {
  int cell_size = 2;             // pixels per image cell (PMVS's csize): one patch per cell and image
  int window = 7;                // patch grid, pixels of the reference image (PMVS's wsize)
  float min_correlation = 0.7f;  // an image matches a patch at this correlation (PMVS's threshold)
  float seed_correlation = 0.4f; // images kept for the optimisation of a new patch
  int min_views = 3;             // a patch needs this many matching images, its reference included
  int rounds = 3;                // expansion + filtering rounds
  double max_angle_deg = 60.0;   // between optical axes of matched images, and between a normal and a view
  double epipolar_px = 2.0;      // feature matches lie this close to the epipolar line
  int max_candidates = 16;       // per feature, tried in order
  SeedOrder seed_order = SeedOrder::Depth;
  bool sparse_seeds = false;
  bool normal_correction = true;   // a patch's normal refined after expansion: a little more accurate, a little slower
  SeedFeatureOptions features;
  int batch = 16;                // patches expanded per parallel batch (small: each batch sees the cells the last one filled)
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct PmvsStats {
  int features = 0;
  int seeds = 0;                 // patches made by matching
  int sparse_seeds = 0;          // of which from sparse points
  std::vector<int> expanded;     // patches after each round's expansion
  std::vector<int> filtered;     // and after its filtering
  int normals_corrected = 0;
  double seconds_match = 0, seconds_expand = 0, seconds_filter = 0;
};

struct SparseSeed {
  Eigen::Vector3d xyz;
  std::vector<int> views;  // indices into the views
};

struct PmvsInput {
  const std::vector<DenseView>* views = nullptr;
  const std::vector<cv::Mat>* greys = nullptr;  // CV_32F, [0, 1], one per view
  std::vector<double> depth_min, depth_max;     // per view (from the sparse points)
  std::vector<SparseSeed> sparse;               // for the sparse_seeds option
};

struct PmvsResult {
  std::vector<Patch> patches;
  PmvsStats stats;
};

PmvsResult runPmvs(const PmvsInput& input, const PmvsOptions& options, const Progress& progress);

// One point per patch: its centre, normal and the mean colour of its matching images; colour(j)
// gives view j's photo (BGR, the view's size) and is called once per view.
PointCloud patchesToCloud(const std::vector<Patch>& patches, const std::vector<DenseView>& views,
                          const std::function<cv::Mat(int)>& colour);

// Patch sets reconstructed separately (view clusters, in the same view indices) as one set: a patch
// is dropped when one kept before it, in one of its matching images' cells, is its neighbour.
std::vector<Patch> mergePatchSets(const std::vector<std::vector<Patch>>& sets, const std::vector<DenseView>& views, int cell_size);

}  // namespace parallax
