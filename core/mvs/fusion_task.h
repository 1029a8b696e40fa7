#pragma once
// The PatchMatch method's last step as a task (docs/ARCHITECTURE.md: tasks): the fusion of
// every view's final depth and normal maps into one cloud, its filters, and fused.ply, from the
// dense workspace's files alone. It needs every map at once, so it is one task; the dense stage
// runs it here or, on a cluster, as a job of its own on a whole node, queued behind the depth maps'
// arrays.
//
// Its plan: {"phase": "fusion", "fp": F, "kind": "geometric",
//            "views": [{"view": V, "name": N, "sources": [S...]}]}
// where V indexes the views of the workspace's sparse model (denseViewsOf), S index the plan's own
// "views" list (the sources that have maps too), and F fingerprints the maps and the options. The
// task writes fused.ply, then .tasks/fusion.json (points and the step's seconds and peak memory),
// then its record .tasks/fused.fusion holding F.
#include <filesystem>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "mvs/depth_map_tasks.h"
#include "mvs/fusion.h"
#include "scene/oriented_box.h"

namespace parallax {

// The fusion and the filters after it.
struct FusedCloudOptions {
  FusionOptions fusion;
  double outlier_std = 0;  // 0: no statistical outlier removal
  int outlier_neighbours = 8;
  double voxel_size = 0;   // 0: no voxel downsampling (scene units)
  bool use_region = false;  // keep only the points inside `region` (the region of interest)
  OrientedBox region;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

// The filters on a fused cloud (either method's), then fused.ply in the workspace; returns the
// filters' seconds. Throws Error naming the workspace when no point is left.
double filterAndWriteCloud(PointCloud& cloud, const FusedCloudOptions& options, const std::filesystem::path& workspace);


std::filesystem::path fusedCloudPath(const std::filesystem::path& workspace);
// {"points", "seconds": {"fusion", "filter"}, "peak_memory_mb"} of the task that made fused.ply.
std::filesystem::path fusionReportPath(const std::filesystem::path& workspace);

// The plan's cloud is there, made from the maps and options its fingerprint names.
bool fusionTaskDone(const std::filesystem::path& workspace, const nlohmann::json& plan);

// Runs the task. Throws Error naming the workspace when no point survives.
void runFusionTask(const DepthMapContext& context, const nlohmann::json& plan, const FusedCloudOptions& options,
                   const Progress& progress);

}  // namespace parallax
