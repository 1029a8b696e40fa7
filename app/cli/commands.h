#pragma once
// The parallax-cli subcommands. Each returns the process exit code (see README: 0 ok, 1 failed,
// 2 usage, 130 cancelled).
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/synthetic_scene.h"
#include "pipeline/pipeline.h"
#include "project/project_lock.h"

namespace parallax::cli {

enum ExitCode { kOk = 0, kFailed = 1, kUsage = 2, kCancelled = 130 };

struct RunRequest {
  std::string project_dir;
  std::string images_dir;   // empty: keep the project's
  std::string preset;       // empty: keep the project's
  std::map<std::string, nlohmann::json> overrides;
  bool force = false;
  std::string until;        // run: stop after this stage (empty: all)
  std::string executor;     // local | slurm (empty: keep the project's)
};

struct StereoRequest {
  std::string left, right, calib, poses;
};
int cmdImportStereo(const Pipeline& pipeline, const RunRequest& req, const StereoRequest& stereo);

// Takes the project's one-writer lock (creating the folder when needed); throws ProjectInUse.
ProjectLock lockProject(const std::string& dir);
int cmdNew(const Pipeline& pipeline, const RunRequest& req);
// Runs the listed stages in order (all when empty), creating the project if needed.
int cmdRunStages(const Pipeline& pipeline, const RunRequest& req, const std::vector<std::string>& stages);
int cmdExport(const std::string& project_or_model, const std::string& format, const std::string& out);
int cmdEvalPoses(const std::string& model, const std::string& gt, const std::string& gt_format, const std::string& json_out);
int cmdImportCameras(const Pipeline& pipeline, const RunRequest& req, const std::string& cameras, const std::string& format,
                     bool intrinsics_only);
int cmdEvalCloud(const std::string& cloud, const std::string& reference, const std::vector<double>& taus,
                 const std::string& align, const std::string& gt, const std::string& gt_format, const std::string& json_out);
int cmdMeshCloud(const Pipeline& pipeline, const std::string& cloud, const std::string& out, const std::string& preset,
                 const nlohmann::json& overrides);
// Adds manual fills (hole ids of mesh/holes.json) or undoes the last one, then runs the holes stage.
int cmdFillHole(const Pipeline& pipeline, const RunRequest& req, const std::vector<int>& ids, bool undo);
// Verifies a project (read-only) and says what a rerun would redo; exit 1 when something is damaged.
int cmdCheck(const Pipeline& pipeline, const std::string& dir);
// Runs task `index` of the stage's current plan (what a cluster job runs); no project lock.
int cmdTask(const Pipeline& pipeline, const std::string& dir, const std::string& stage, size_t index);
int cmdSample(const std::string& dir, const SampleOptions& options);

struct RoiRequest {
  std::string project_dir;
  bool show = false;
  std::vector<double> set;       // centre x y z, size sx sy sz
  std::vector<double> rotation;  // degrees about x, y, z (applied in that order)
  std::string mode;              // "auto" or "off" (empty: --set or --show)
};
// Shows the project's region of interest, or sets it (a box, automatic, or none).
int cmdRoi(const RoiRequest& request);
int cmdRender(const std::string& source, const std::string& out, const std::string& view, int width, int height,
              double point_size, bool cameras, bool verbose = false, const std::string& mode = "auto", int turntable = 0);

}  // namespace parallax::cli
