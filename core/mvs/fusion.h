#pragma once
// Fusion of depth and normal maps into one cloud. Each pixel that no earlier point used is
// projected into its view's sources; the source pixels that agree on depth (relative), normal
// (angle) and reprojection (forward-backward, pixels) join it; with at least min_views views
// agreeing (itself included), the mean position, normal and colour become one point, and every
// pixel that joined is used up, so a surface seen by many views gives one point, not one per view.
#include <vector>

#include <opencv2/core.hpp>

#include "base/progress.h"
#include "mvs/depth_map.h"
#include "mvs/dense_view.h"
#include "scene/point_cloud.h"

namespace parallax {

struct FusionOptions {
  int min_views = 3;
  double max_depth_error = 0.01;   // relative
  double max_normal_deg = 30.0;
  double max_reproj_px = 2.0;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct FusionInput {
  const DenseView* view = nullptr;
  const DepthMap* depth = nullptr;
  const NormalMap* normal = nullptr;
  const cv::Mat* colour = nullptr;   // BGR, view size
  std::vector<int> sources;          // indices into the inputs
};

PointCloud fuseDepthMaps(const std::vector<FusionInput>& inputs, const FusionOptions& options, const Progress& progress);

// Drops points whose mean distance to their k nearest neighbours exceeds the cloud's mean of that
// by more than std_ratio standard deviations.
void removeStatisticalOutliers(PointCloud& cloud, int k, double std_ratio);
// Drops points with fewer than min_neighbours other points within radius (PCL's radius filter).
void removeRadiusOutliers(PointCloud& cloud, double radius, int min_neighbours);
// One point per occupied voxel (the mean of its points, normal renormalised).
void voxelDownsample(PointCloud& cloud, double voxel_size);

}  // namespace parallax
