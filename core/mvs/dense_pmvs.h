#pragma once
// The dense stage's second method (dense.method = pmvs): PMVS over the undistorted workspace,
// optionally view cluster by view cluster (each a task in .tasks/, its patches in
// clusters/cluster_NNN.patch, reused by a resumed run), merged into patches.patch and one cloud.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "mvs/dense_view.h"
#include "mvs/pmvs.h"
#include "mvs/view_selection.h"
#include "scene/point_cloud.h"
#include "scene/reconstruction.h"

namespace parallax {

struct PatchDenseInput {
  const Reconstruction* model = nullptr;     // the undistorted model (its points seed and cluster)
  const std::vector<DenseView>* views = nullptr;
  std::vector<char> usable;                  // per view: its photo and plan are fine
  const std::vector<ViewPlan>* plans = nullptr;
  std::vector<std::string> image_fp;         // per view: fingerprint of its undistorted photo
  std::filesystem::path workspace;
};

struct PatchDenseReport {
  int clusters = 1;
  int reused = 0;            // cluster tasks reused from an earlier run
  int views_used = 0;        // views that match at least one patch
  size_t patches_before_merge = 0;
  PmvsStats stats;           // summed over the clusters
  nlohmann::json toJson() const;
};

// max_cluster_views 0: one cluster of every usable view.
PointCloud patchDense(const PatchDenseInput& input, const PmvsOptions& options, int max_cluster_views,
                      const Progress& progress, PatchDenseReport* report);

}  // namespace parallax
