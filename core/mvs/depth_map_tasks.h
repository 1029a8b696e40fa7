#pragma once
// The per-view depth-map steps of the PatchMatch method as tasks (docs/ARCHITECTURE.md: tasks):
// task i of a phase computes one view's depth and normal maps from the dense
// workspace's files alone (images/, sparse/, the sources' photometric maps) and what the phase's
// plan says of that view (its sources, depth range, fingerprint). The dense reconstruction runs
// them here one after another, or hands them to an executor (a cluster's job array); either way
// the same function computes the same maps.
//
// A phase's plan: {"phase": "photometric" | "geometric",
//                  "views": [{"view": V, "name": N, "fp": F, "depth_min": a, "depth_max": b, "sources": [S...],
//                             "mask": M (optional)}]}
// where V and S index the views of the workspace's sparse model (denseViewsOf), F is the
// fingerprint recorded beside the maps (.tasks/N.phase) once they are in place, and M the
// workspace-relative PNG of the pixels that may get a depth (mvs/view_mask.h).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "mvs/dense_view.h"
#include "mvs/patch_match.h"
#include "scene/reconstruction.h"

namespace parallax {

// What every depth-map task reads from the workspace: the undistorted model and its views, and the
// sparse points each view sees (the seeds of its first depths). Both the main process and a job
// build it from the same files, so their depth maps are the same to the bit.
struct DepthMapContext {
  std::filesystem::path workspace;
  Reconstruction model;
  std::vector<DenseView> views;
  std::map<int, std::vector<Eigen::Vector3d>> seeds;  // image id -> the sparse points it sees
};

DepthMapContext loadDepthMapContext(const std::filesystem::path& workspace);  // throws Error naming the file

// Where a view's maps of a phase go.
std::filesystem::path depthMapPath(const std::filesystem::path& workspace, const std::string& view, const std::string& phase);
std::filesystem::path normalMapPath(const std::filesystem::path& workspace, const std::string& view, const std::string& phase);
std::filesystem::path depthTaskRecord(const std::filesystem::path& workspace, const std::string& view, const std::string& phase);
// Why the view's pixels have a depth or none (the photometric phase's PixelVerdicts as JSON, and the
// verdict of every pixel as an 8-bit PNG: 0 matched, 1 flat, 2 dark, 3 noisy, 4 unmatched, 5 border,
// 6 outside the region or mask).
std::filesystem::path verdictsPath(const std::filesystem::path& workspace, const std::string& view);
std::filesystem::path verdictMaskPath(const std::filesystem::path& workspace, const std::string& view);
nlohmann::json verdictsJson(const PixelVerdicts& v);
// The views' verdicts as shares of their photos ({"views": [{"view", "matched", "flat", "dark", "noisy",
// "unmatched"} in %], "total": the same over all}), and a warning in the log for each view that lost
// a large share of its photo to darkness or noise, saying so in words. Views without a verdicts file
// (maps of an older build) are left out.
nlohmann::json pixelVerdictReport(const std::filesystem::path& workspace, const std::vector<std::string>& views);

// Task `index` of the plan is done: its maps are there and recorded with the plan's fingerprint.
bool depthMapTaskDone(const std::filesystem::path& workspace, const nlohmann::json& plan, size_t index);

// Runs task `index` of the plan: writes the view's maps atomically, then its record. The options are
// the dense stage's PatchMatch options; `geometric_iterations` the rounds of the geometric phase.
void runDepthMapTask(const DepthMapContext& context, const nlohmann::json& plan, size_t index, const PatchMatchOptions& options,
                     int geometric_iterations, const Progress& progress);

}  // namespace parallax
