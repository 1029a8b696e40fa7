#pragma once
// The whole dense reconstruction in a COLMAP-style workspace folder:
//   images/       the registered photos, undistorted to pinhole at the dense resolution
//   sparse/       their cameras and poses (COLMAP text; PINHOLE, one camera per image)
//   stereo/depth_maps/<image>.{photometric,geometric}.bin, stereo/normal_maps/...  (COLMAP arrays)
//   stereo/patch-match.cfg, stereo/fusion.cfg  (what COLMAP's own tools read)
//   (method pmvs: no depth maps; patches.patch, PMVS's patch file, and clusters/ instead)
//   fused.ply     the fused cloud (x y z nx ny nz red green blue, binary)
//   summary.json  points, views, time per step, peak memory, views that failed and why
// Every view's undistortion and depth map is a task that reads only workspace/project files and
// writes only its own, recorded in .tasks/ with a fingerprint of its inputs and parameters, so a
// cancelled or killed run reuses the finished ones. The depth maps (mvs/depth_map_tasks.h) and the
// fusion (mvs/fusion_task.h) can run on an executor: three phases, photometric then geometric, each
// a set of per-view tasks, then the fusion, one task.
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "mvs/fusion.h"
#include "mvs/fusion_task.h"
#include "mvs/patch_match.h"
#include "mvs/pmvs.h"
#include "mvs/view_selection.h"
#include "scene/reconstruction.h"

namespace parallax {

enum class DenseMethod { PatchMatch, Pmvs };

// The tasks of one phase of the dense stage (mvs/depth_map_tasks.h: a depth-map phase, an item a
// view; mvs/dense_pmvs.h: PMVS, an item a view cluster): local(k, p) computes item k in this
// process, done(k) says whether item k is done, output(k) is the file item k writes last.
struct DensePhase {
  nlohmann::json plan;  // what a task needs besides the workspace's files; plan["phase"] names it
  size_t items = 0;
  std::function<void(size_t, const Progress&)> local;
  std::function<bool(size_t)> done;
  std::function<std::filesystem::path(size_t)> output;
  size_t per_task = 0;  // items per task (0: as the executor finds best)
  double weight = 1.0;  // its share of the progress, relative to the other phases
  bool whole_node = false;  // one task that needs every core and the memory of a machine (the fusion)
};
// Runs the phases in order, each only once every task of the one before is done. An executor may
// run them elsewhere instead (a cluster's job arrays, queued together) and returns once every task
// of every phase is done.
using DenseTaskRunner = std::function<void(const std::vector<DensePhase>& phases, const Progress& progress)>;

// The phases one after another, here (what a null DenseOptions::run_tasks means).
void runDensePhasesHere(const std::vector<DensePhase>& phases, const Progress& progress);

struct DenseOptions {
  DenseMethod method = DenseMethod::PatchMatch;
  int max_image_size = 1600;
  ViewSelectionOptions views;
  PatchMatchOptions patch_match;
  int geometric_iterations = 1;
  FusionOptions fusion;
  double outlier_std = 0;   // 0: no statistical outlier removal
  int outlier_neighbours = 8;
  double voxel_size = 0;    // 0: no voxel downsampling (scene units)
  PmvsOptions pmvs;         // method Pmvs (its min_views is fusion.min_views)
  int max_cluster_views = 0;  // method Pmvs: views per cluster (0: one cluster)
  // The region of interest: "off", or a JSON file with a box (scene/oriented_box.h) the fused
  // cloud is cropped to. "auto" is the dense stage's to resolve (it writes the box it estimates to
  // dense/roi.json and passes that); here it crops nothing.
  std::string roi = "off";
  // Within the region's silhouette, also leave out what looks like background (mvs/view_mask.h's
  // cutBackground): for an object on a turntable or before a plain backdrop.
  bool cut_background = false;
  // The user's masks (io/photo_masks.h): image name -> mask file. A view matches only where its
  // mask, undistorted with its photo, is white (and inside the region's silhouette).
  std::map<std::string, std::string> photo_masks;
  DenseTaskRunner run_tasks;  // null: the depth maps (PMVS clusters) one after another, here
  // Throws Error naming the field when a value is one the methods cannot work with (the checks
  // of the nested options included).
  void check() const;
};

// The PMVS options a dense run uses (its min_views is the fusion's).
PmvsOptions pmvsOptionsOf(const DenseOptions& options);
// The fusion task's options (mvs/fusion_task.h) a PatchMatch run uses.
FusedCloudOptions fusedCloudOptionsOf(const DenseOptions& options);

struct DenseReport {
  size_t points = 0;
  int views = 0;           // registered views
  std::string method = "patchmatch";
  int depth_maps = 0;      // views with a depth map (PMVS: views that match a patch)
  int reused = 0;          // depth-map tasks reused from an earlier run
  std::vector<std::pair<std::string, std::string>> problems;  // view, why it was skipped
  nlohmann::json toJson() const;
  nlohmann::json seconds = nlohmann::json::object();
  double peak_memory_mb = 0;
  nlohmann::json pmvs;     // method pmvs: seeds, patches per round, clusters
  nlohmann::json pixels;   // method patchmatch: why the photos' pixels have a depth or none (pixelVerdictReport)
};

// Throws Error when nothing can be done (no registered cameras, every view failed); views that
// cannot be processed are listed in the report, the others still are.
DenseReport reconstructDense(const Reconstruction& sparse, const std::filesystem::path& image_dir,
                             const std::filesystem::path& workspace, const DenseOptions& options, const Progress& progress);

// Peak resident memory of this process so far, megabytes.
double peakMemoryMb();

}  // namespace parallax
