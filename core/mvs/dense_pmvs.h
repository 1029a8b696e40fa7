#pragma once
// The dense stage's second method (dense.method = pmvs): PMVS over the undistorted workspace,
// optionally view cluster by view cluster, merged into patches.patch and one cloud. Each cluster
// is a task (plan "dense.pmvs", docs/ARCHITECTURE.md: tasks) that reads only the workspace's
// files and writes clusters/cluster_NNN.patch and its .stats.json, recorded in .tasks/ and reused
// by a resumed run; here one after another, or on the project's executor (a cluster's job array).
//
// The plan: {"phase": "pmvs", "sparse_seeds": B,
//            "clusters": [{"name": N, "fp": F, "views": [V...], "depth_min": [..], "depth_max": [..]}]}
// where V indexes the views of the workspace's model (denseViewsOf) and the depth ranges are the
// cluster's views' own.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "mvs/dense_reconstructor.h"
#include "mvs/dense_view.h"
#include "mvs/depth_map_tasks.h"
#include "mvs/pmvs.h"
#include "mvs/view_selection.h"
#include "scene/point_cloud.h"
#include "scene/reconstruction.h"

namespace parallax {

struct PatchDenseInput {
  const DepthMapContext* context = nullptr;  // the workspace's model (its points seed and cluster) and views
  std::vector<char> usable;                  // per view: its photo and plan are fine
  const std::vector<ViewPlan>* plans = nullptr;
  std::vector<std::string> image_fp;         // per view: fingerprint of its undistorted photo
  DenseTaskRunner run_tasks;                 // null: the clusters one after another, here
};

// Cluster k of the plan is done: its patches and statistics are there, recorded with its fingerprint.
bool pmvsClusterDone(const std::filesystem::path& workspace, const nlohmann::json& plan, size_t k);
std::filesystem::path pmvsClusterPath(const std::filesystem::path& workspace, const nlohmann::json& plan, size_t k);
// Runs cluster k of the plan (the same function in this process and in a cluster's job).
void runPmvsClusterTask(const DepthMapContext& context, const nlohmann::json& plan, size_t k, const PmvsOptions& options,
                        const Progress& progress);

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
