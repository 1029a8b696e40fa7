#include "mvs/depth_map_tasks.h"

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "base/timer.h"

#include <algorithm>
#include <cmath>
#include "io/image_codec.h"
#include "io/model_io.h"
#include "mvs/depth_map.h"
#include "mvs/matching_image.h"
#include "mvs/undistort.h"
#include "tasks/task_record.h"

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

fs::path verdictsPath(const fs::path& workspace, const std::string& view) {
  return workspace / "stereo" / "verdicts" / (view + ".json");
}
fs::path verdictMaskPath(const fs::path& workspace, const std::string& view) {
  return workspace / "stereo" / "verdicts" / (view + ".png");
}

nlohmann::json verdictsJson(const PixelVerdicts& v) {
  return {{"pixels", v.pixels}, {"matched", v.matched},     {"flat", v.flat},     {"dark", v.dark},
          {"noisy", v.noisy},   {"unmatched", v.unmatched}, {"border", v.border}, {"outside", v.outside}};
}

namespace {

void writeVerdicts(const fs::path& workspace, const std::string& view, const PatchMatchResult& r, const MatchingImage& ref) {
  ensureWritableDir(verdictsPath(workspace, view).parent_path());
  nlohmann::json j = verdictsJson(r.verdicts);
  j["noise"] = ref.noise;
  j["grey_level"] = ref.level;
  const fs::path mask = verdictMaskPath(workspace, view);
  const fs::path tmp = mask.parent_path() / ("." + mask.filename().string() + ".tmp.png");
  writeImage(tmp, r.verdict_mask);
  commitAtomic(tmp, mask);
  writeTextAtomic(verdictsPath(workspace, view), j.dump(2) + "\n");
}

}  // namespace

nlohmann::json pixelVerdictReport(const fs::path& workspace, const std::vector<std::string>& views) {
  static const char* kKinds[] = {"matched", "flat", "dark", "noisy", "unmatched", "outside"};
  nlohmann::json out = {{"views", nlohmann::json::array()}};
  std::map<std::string, double> total;
  double total_pixels = 0;
  for (const std::string& name : views) {
    const fs::path p = verdictsPath(workspace, name);
    if (!fs::exists(p)) continue;
    const nlohmann::json v = readJsonFile(p, "a depth map's pixel verdicts");
    const double pixels = std::max(1.0, v.value("pixels", 0.0));
    nlohmann::json row = {{"view", name}};
    for (const char* k : kKinds) {
      const double n = v.value(k, 0.0);
      row[k] = std::round(1000.0 * n / pixels) / 10.0;
      total[k] += n;
    }
    total_pixels += pixels;
    out["views"].push_back(row);
    const double dark = row["dark"].get<double>(), noisy = row["noisy"].get<double>();
    if (dark >= 20.0) logWarn("dense: ", dark, " % of ", name, " was too dark to match (its texture lies within a few grey levels of black)");
    if (noisy >= 20.0) logWarn("dense: ", noisy, " % of ", name, " was too noisy to match (its texture is weaker than the photo's grain)");
  }
  if (total_pixels > 0)
    for (const char* k : kKinds) out["total"][k] = std::round(1000.0 * total[k] / total_pixels) / 10.0;
  return out;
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
  const float smoothing = patchMatchSmoothing(options);
  const auto imageOf = [&](size_t i, int noise_spacing) {
    return matchingImage(readLuminance(luminancePath(c.workspace, c.views[i].name)), smoothing, noise_spacing);
  };
  Timer timer;
  // The photos are needed unless the geometric phase only passes the photometric maps on.
  const bool match = phase == "photometric" || (geometric_iterations > 0 && !sources.empty());
  const MatchingImage ref = match ? imageOf(vi, options.window_step) : MatchingImage();
  std::vector<cv::Mat> greys;
  if (match)
    for (size_t s : sources) greys.push_back(imageOf(s, 0).grey);
  PatchMatchProblem prob;
  prob.ref = &v;
  prob.ref_grey = &ref.grey;
  prob.ref_noise = ref.noise;
  prob.ref_level = ref.level;
  prob.depth_min = t.at("depth_min").get<double>();
  prob.depth_max = t.at("depth_max").get<double>();
  cv::Mat mask;
  if (t.contains("mask")) {
    mask = readImage(c.workspace / t.at("mask").get<std::string>(), ImageMode::Grey);
    prob.mask = &mask;
  }
  DepthMap depth;
  NormalMap normal;
  if (phase == "photometric") {
    for (size_t k = 0; k < sources.size(); ++k) prob.sources.push_back({&c.views[sources[k]], &greys[k], nullptr});
    const auto seeds = c.seeds.find(v.image_id);
    if (seeds != c.seeds.end()) prob.seed_points = seeds->second;
    prob.want_verdicts = true;
    PatchMatchResult r = runPatchMatch(prob, options, progress);
    writeVerdicts(c.workspace, v.name, r, ref);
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
