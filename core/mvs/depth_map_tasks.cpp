#include "mvs/depth_map_tasks.h"

#include "base/error.h"
#include "base/log.h"
#include "base/timer.h"
#include "io/model_io.h"
#include "mvs/depth_map.h"
#include "mvs/undistort.h"
#include "pipeline/task_record.h"

namespace parallax {

namespace fs = std::filesystem;

DepthMapContext loadDepthMapContext(const fs::path& workspace) {
  DepthMapContext c;
  c.workspace = workspace;
  c.model = readColmapText(workspace / "sparse");
  c.views = denseViewsOf(c.model);
  for (const auto& [pid, p] : c.model.points)
    for (const auto& el : p.track) c.seeds[el.image_id].push_back(p.xyz);
  return c;
}

fs::path depthMapPath(const fs::path& workspace, const std::string& view, const std::string& phase) {
  return workspace / "stereo" / "depth_maps" / (view + "." + phase + ".bin");
}
fs::path normalMapPath(const fs::path& workspace, const std::string& view, const std::string& phase) {
  return workspace / "stereo" / "normal_maps" / (view + "." + phase + ".bin");
}
fs::path depthTaskRecord(const fs::path& workspace, const std::string& view, const std::string& phase) {
  return workspace / ".tasks" / (view + "." + phase);
}

bool depthMapTaskDone(const fs::path& workspace, const nlohmann::json& plan, size_t index) {
  const std::string phase = plan.at("phase").get<std::string>();
  const auto& t = plan.at("views").at(index);
  const std::string name = t.at("name").get<std::string>();
  return taskDone(depthTaskRecord(workspace, name, phase), t.at("fp").get<std::string>()) && fs::exists(depthMapPath(workspace, name, phase)) &&
         fs::exists(normalMapPath(workspace, name, phase));
}

void runDepthMapTask(const DepthMapContext& c, const nlohmann::json& plan, size_t index, const PatchMatchOptions& options,
                     int geometric_iterations, const Progress& progress) {
  const std::string phase = plan.at("phase").get<std::string>();
  if (phase != "photometric" && phase != "geometric") throw Error("depth-map plan", "unknown phase '" + phase + "'");
  const auto& t = plan.at("views").at(index);
  const size_t vi = t.at("view").get<size_t>();
  if (vi >= c.views.size() || c.views[vi].name != t.at("name").get<std::string>())
    throw Error((c.workspace / "sparse").string(), "does not hold the view '" + t.at("name").get<std::string>() +
                                                       "' the plan names (the workspace changed since the plan was made)");
  const DenseView& v = c.views[vi];
  std::vector<size_t> sources;
  for (const auto& s : t.at("sources")) {
    sources.push_back(s.get<size_t>());
    if (sources.back() >= c.views.size()) throw Error("depth-map plan", "view " + v.name + " names a source that is not in the model");
  }
  const auto greyOf = [&](size_t i) { return matchingImage(readUndistortedPhoto(c.workspace / "images" / c.views[i].name)); };
  Timer timer;
  // The photos are needed unless the geometric phase only passes the photometric maps on.
  const bool match = phase == "photometric" || (geometric_iterations > 0 && !sources.empty());
  const cv::Mat ref = match ? greyOf(vi) : cv::Mat();
  std::vector<cv::Mat> greys;
  if (match)
    for (size_t s : sources) greys.push_back(greyOf(s));
  PatchMatchProblem prob;
  prob.ref = &v;
  prob.ref_grey = &ref;
  prob.depth_min = t.at("depth_min").get<double>();
  prob.depth_max = t.at("depth_max").get<double>();
  DepthMap depth;
  NormalMap normal;
  if (phase == "photometric") {
    for (size_t k = 0; k < sources.size(); ++k) prob.sources.push_back({&c.views[sources[k]], &greys[k], nullptr});
    const auto seeds = c.seeds.find(v.image_id);
    if (seeds != c.seeds.end()) prob.seed_points = seeds->second;
    PatchMatchResult r = runPatchMatch(prob, options, progress);
    depth = std::move(r.depth);
    normal = std::move(r.normal);
  } else {
    // Geometric: start from the view's photometric maps and ask its sources' to agree.
    depth = readDepthMap(depthMapPath(c.workspace, v.name, "photometric"));
    normal = readNormalMap(normalMapPath(c.workspace, v.name, "photometric"));
    if (geometric_iterations > 0 && !sources.empty()) {
      std::vector<DepthMap> depths;
      for (size_t s : sources) depths.push_back(readDepthMap(depthMapPath(c.workspace, c.views[s].name, "photometric")));
      for (size_t k = 0; k < sources.size(); ++k) prob.sources.push_back({&c.views[sources[k]], &greys[k], &depths[k]});
      prob.init_depth = &depth;
      prob.init_normal = &normal;
      prob.geometric = true;
      PatchMatchOptions o = options;
      o.iterations = geometric_iterations;
      PatchMatchResult r = runPatchMatch(prob, o, progress);
      depth = std::move(r.depth);
      normal = std::move(r.normal);
    }
  }
  writeDepthMap(depthMapPath(c.workspace, v.name, phase), depth);
  writeNormalMap(normalMapPath(c.workspace, v.name, phase), normal);
  markTaskDone(depthTaskRecord(c.workspace, v.name, phase), t.at("fp").get<std::string>());
  logDebug("dense: ", v.name, " ", phase, " depth map in ", timer.seconds(), " s");
  progress.report(1.0, "depth map " + v.name);
}

}  // namespace parallax
