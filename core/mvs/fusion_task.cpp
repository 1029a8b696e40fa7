#include "mvs/fusion_task.h"

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/option_check.h"
#include "base/timer.h"
#include "io/ply_cloud.h"
#include "mvs/dense_reconstructor.h"
#include "mvs/depth_map.h"
#include "mvs/undistort.h"
#include "tasks/task_record.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

fs::path fusionRecord(const fs::path& workspace) { return workspace / ".tasks" / "fused.fusion"; }

}  // namespace

double filterAndWriteCloud(PointCloud& cloud, const FusedCloudOptions& options, const fs::path& workspace) {
  const Timer step;
  if (options.use_region) {
    std::vector<bool> keep(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) keep[i] = options.region.contains(cloud.xyz[i].cast<double>());
    const size_t before = cloud.size();
    cloud.filter(keep);
    if (cloud.size() == 0)
      throw Error(workspace.string(), "the region of interest holds none of the " + std::to_string(before) +
                                          " fused points (a box set by hand in the wrong place? dense.roi off uses them all)");
  }
  if (options.outlier_std > 0) removeStatisticalOutliers(cloud, options.outlier_neighbours, options.outlier_std);
  if (options.voxel_size > 0) voxelDownsample(cloud, options.voxel_size);
  const double seconds = step.seconds();
  if (cloud.size() == 0) throw Error(workspace.string(), "no points survived fusion (too little texture, or views that do not overlap)");
  writeCloudPly(cloud, fusedCloudPath(workspace));
  return seconds;
}

fs::path fusedCloudPath(const fs::path& workspace) { return workspace / "fused.ply"; }
fs::path fusionReportPath(const fs::path& workspace) { return workspace / ".tasks" / "fusion.json"; }

bool fusionTaskDone(const fs::path& workspace, const nlohmann::json& plan) {
  return taskDone(fusionRecord(workspace), plan.at("fp").get<std::string>()) && fs::exists(fusedCloudPath(workspace)) &&
         fs::exists(fusionReportPath(workspace));
}

void runFusionTask(const DepthMapContext& c, const nlohmann::json& plan, const FusedCloudOptions& options, const Progress& progress) {
  if (plan.at("phase") != "fusion") throw Error("fusion plan", "is the plan of phase '" + plan.at("phase").get<std::string>() + "'");
  const std::string kind = plan.at("kind").get<std::string>();
  const nlohmann::json& items = plan.at("views");
  const size_t n = items.size();
  Timer step;
  // Every view's maps and photo at once: a point gathers the pixels of all its sources.
  std::vector<DepthMap> depths(n);
  std::vector<NormalMap> normals(n);
  std::vector<cv::Mat> colours(n);
  std::vector<FusionInput> inputs(n);
  for (size_t k = 0; k < n; ++k) {
    progress.check();
    const size_t vi = items[k].at("view").get<size_t>();
    const std::string name = items[k].at("name").get<std::string>();
    if (vi >= c.views.size() || c.views[vi].name != name)
      throw Error((c.workspace / "sparse").string(),
                  "does not hold the view '" + name + "' the fusion plan names (the workspace changed since the plan was made)");
    depths[k] = readDepthMap(depthMapPath(c.workspace, name, kind));
    normals[k] = readNormalMap(normalMapPath(c.workspace, name, kind));
    colours[k] = readUndistortedPhoto(c.workspace / "images" / name);
    inputs[k] = {&c.views[vi], &depths[k], &normals[k], &colours[k], {}};
    for (const auto& s : items[k].at("sources")) {
      const size_t si = s.get<size_t>();
      if (si >= n) throw Error("fusion plan", "view " + name + " names a source that has no maps");
      inputs[k].sources.push_back(static_cast<int>(si));
    }
  }
  PointCloud cloud = fuseDepthMaps(inputs, options.fusion, progress.sub(0.0, 0.9));
  const double fusion_s = step.seconds();
  const double filter_s = filterAndWriteCloud(cloud, options, c.workspace);
  const nlohmann::json report = {{"points", cloud.size()},
                                 {"seconds", {{"fusion", fusion_s}, {"filter", filter_s}}},
                                 {"peak_memory_mb", peakMemoryMb()}};
  writeTextAtomic(fusionReportPath(c.workspace), report.dump() + "\n");
  markTaskDone(fusionRecord(c.workspace), plan.at("fp").get<std::string>());
  progress.report(1.0, std::to_string(cloud.size()) + " points");
}

void FusedCloudOptions::check() const {
  fusion.check();
  requireAtLeast("dense.outlier_std", outlier_std, 0);
  requireAtLeast("dense.outlier_neighbours", outlier_neighbours, 1);
  requireAtLeast("dense.voxel_size", voxel_size, 0);
}

}  // namespace parallax
