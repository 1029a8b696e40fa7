#include "mvs/dense_reconstructor.h"

#include <sys/resource.h>

#include <algorithm>
#include <map>
#include <mutex>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/thread_pool.h"
#include "base/timer.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "mvs/dense_pmvs.h"
#include "mvs/depth_map_tasks.h"
#include "mvs/undistort.h"
#include "pipeline/task_record.h"

namespace parallax {

namespace fs = std::filesystem;

double peakMemoryMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

nlohmann::json DenseReport::toJson() const {
  nlohmann::json j;
  j["method"] = method;
  j["points"] = points;
  j["views"] = views;
  j["depth_maps"] = depth_maps;
  j["depth_maps_reused"] = reused;
  j["seconds"] = seconds;
  j["peak_memory_mb"] = peak_memory_mb;
  j["skipped_views"] = nlohmann::json::array();
  for (const auto& [v, why] : problems) j["skipped_views"].push_back({{"view", v}, {"problem", why}});
  if (!pmvs.is_null()) j["pmvs"] = pmvs;
  if (!pixels.is_null()) j["pixels"] = pixels;
  return j;
}

namespace {

std::string viewKey(const DenseView& v) {
  std::string s = v.name + "|" + std::to_string(v.width) + "x" + std::to_string(v.height);
  for (int i = 0; i < 9; ++i) s += "|" + keyNumber(v.K(i / 3, i % 3));
  for (int i = 0; i < 9; ++i) s += "|" + keyNumber(v.R(i / 3, i % 3));
  for (int i = 0; i < 3; ++i) s += "|" + keyNumber(v.t(i));
  return s;
}

// Bumped whenever the depth-map algorithm changes, so depth maps of an older build are not reused.
constexpr int kDepthMapRevision = 3;

std::string patchMatchKey(const PatchMatchOptions& o) {
  return "rev" + std::to_string(kDepthMapRevision) + "|" + std::to_string(o.window_radius) + "|" + std::to_string(o.window_step) + "|" + std::to_string(o.iterations) + "|" +
         keyNumber(o.sigma_color) + "|" + keyNumber(o.sigma_spatial) + "|" + std::to_string(o.top_k) + "|" + keyNumber(o.max_cost) + "|" +
         keyNumber(o.geom_weight) + "|" + keyNumber(o.geom_max_error) + "|" + std::to_string(o.seed) + "|" +
         std::to_string(o.coarse_to_fine) + "|" + std::to_string(o.fine_iterations) + "|" + std::to_string(o.coarse_min_size) +
         "|" + std::to_string(o.geometric_neighbours);
}

struct Workspace {
  fs::path root;
  fs::path images() const { return root / "images"; }
  fs::path depth(const std::string& n, const char* kind) const { return depthMapPath(root, n, kind); }
  fs::path normal(const std::string& n, const char* kind) const { return normalMapPath(root, n, kind); }
  fs::path task(const std::string& n, const char* kind) const { return depthTaskRecord(root, n, kind); }
};

// Filters, writes fused.ply and summary.json: the end of either method.
void finishCloud(PointCloud& cloud, const fs::path& workspace, const DenseOptions& opt, DenseReport& report, const Progress& progress) {
  report.seconds["filter"] = filterAndWriteCloud(cloud, fusedCloudOptionsOf(opt), workspace);
  report.points = cloud.size();
  report.peak_memory_mb = peakMemoryMb();
  writeTextAtomic(workspace / "summary.json", report.toJson().dump(2) + "\n");
  progress.report(1.0, std::to_string(cloud.size()) + " points");
}

}  // namespace

FusedCloudOptions fusedCloudOptionsOf(const DenseOptions& options) {
  FusedCloudOptions o;
  o.fusion = options.fusion;
  o.outlier_std = options.outlier_std;
  o.outlier_neighbours = options.outlier_neighbours;
  o.voxel_size = options.voxel_size;
  return o;
}

PmvsOptions pmvsOptionsOf(const DenseOptions& options) {
  PmvsOptions o = options.pmvs;
  o.min_views = options.fusion.min_views;
  return o;
}

void runDensePhasesHere(const std::vector<DensePhase>& phases, const Progress& progress) {
  double total = 0, before = 0;
  for (const DensePhase& phase : phases) total += phase.weight;
  for (const DensePhase& phase : phases) {
    const Progress sub = progress.sub(before / total, (before + phase.weight) / total);
    before += phase.weight;
    for (size_t k = 0; k < phase.items; ++k) {
      sub.check();
      if (!phase.done(k)) phase.local(k, sub.sub(static_cast<double>(k) / phase.items, static_cast<double>(k + 1) / phase.items));
    }
  }
}

DenseReport reconstructDense(const Reconstruction& sparse, const fs::path& image_dir, const fs::path& workspace,
                             const DenseOptions& opt, const Progress& progress) {
  DenseReport report;
  if (sparse.numRegistered() < 2)
    throw Error(workspace.string(), "dense reconstruction needs at least 2 registered cameras (this model has " +
                                        std::to_string(sparse.numRegistered()) + "): run sfm or import known cameras first");
  const Workspace ws{workspace};
  for (const char* sub : {"images", "sparse", "stereo/depth_maps", "stereo/normal_maps", ".tasks"}) ensureWritableDir(workspace / sub);

  Timer step;
  const Reconstruction model = undistortedModel(sparse, opt.max_image_size);
  std::vector<DenseView> views = denseViewsOf(model);
  report.views = static_cast<int>(views.size());
  const int n = static_cast<int>(views.size());
  std::vector<std::string> problem(n);
  std::vector<char> photo_ok(n, 1);  // the undistorted photo exists (it can serve as a source)

  // 1. Undistortion, one task per image.
  std::vector<std::string> image_fp(n);
  {
    std::mutex mu;
    ThreadPool::global().parallelFor(n, [&](size_t i) {
      progress.check();
      const Image& img = model.images.at(views[i].image_id);
      const Camera& src = sparse.cameras.at(sparse.images.at(img.image_id).camera_id);
      const Camera& dst = model.cameras.at(img.image_id);
      const fs::path in = image_dir / img.name, out = ws.images() / img.name;
      std::string key = fileStamp(in) + "|luminance|" + cameraModelName(src.model);
      for (double p : src.params) key += "|" + keyNumber(p);
      key += "|" + viewKey(views[i]);
      const std::string fp = hexHash(fnv1a(key));
      image_fp[i] = fp;
      if (!fs::exists(in)) {
        std::lock_guard<std::mutex> lock(mu);
        problem[i] = "its photo " + in.string() + " has gone (moved or deleted)";
        photo_ok[i] = 0;
        return;
      }
      const fs::path luminance = luminancePath(workspace, img.name);
      if (taskDone(ws.task(img.name, "undistort"), fp) && fs::exists(out) && fs::exists(luminance)) return;
      try {
        undistortImage(src, dst, in, out, luminance);
      } catch (const Error& e) {
        std::lock_guard<std::mutex> lock(mu);
        problem[i] = e.what();
        photo_ok[i] = 0;
        return;
      }
      markTaskDone(ws.task(img.name, "undistort"), fp);
    });
    writeColmapText(model, workspace / "sparse");
  }
  report.seconds["undistort"] = step.seconds();
  progress.report(0.05, "undistorted " + std::to_string(n) + " images");

  // Everything from here on reads the model back from the workspace, as a cluster's job does, so
  // the depth maps are the same wherever they are computed.
  const DepthMapContext ctx = loadDepthMapContext(workspace);
  const Reconstruction& model_ws = ctx.model;
  bool same_views = ctx.views.size() == views.size();
  for (size_t i = 0; same_views && i < views.size(); ++i) same_views = ctx.views[i].name == views[i].name;
  if (!same_views) throw Error((workspace / "sparse").string(), "does not hold the views just written (changed by another program?)");
  views = ctx.views;

  // 2. Source views and depth ranges.
  const std::vector<ViewPlan> plans = planViews(model_ws, views, opt.views);
  for (int i = 0; i < n; ++i)
    if (problem[i].empty() && !plans[i].problem.empty()) problem[i] = plans[i].problem;
  // A source whose photo is unusable is dropped from its references' lists.
  std::vector<std::vector<int>> sources(n);
  for (int i = 0; i < n; ++i)
    for (int s : plans[i].sources)
      if (photo_ok[s]) sources[i].push_back(s);
  for (int i = 0; i < n; ++i)
    if (problem[i].empty() && sources[i].empty()) problem[i] = "none of its source views could be read";
  {
    std::string pm_cfg, fusion_cfg;
    for (int i = 0; i < n; ++i) {
      if (!problem[i].empty()) continue;
      pm_cfg += views[i].name + "\n";
      std::string list;
      for (int s : sources[i]) list += (list.empty() ? "" : ", ") + views[s].name;
      pm_cfg += list + "\n";
      fusion_cfg += views[i].name + "\n";
    }
    writeTextAtomic(workspace / "stereo" / "patch-match.cfg", pm_cfg);
    writeTextAtomic(workspace / "stereo" / "fusion.cfg", fusion_cfg);
  }

  if (opt.method == DenseMethod::Pmvs) {
    step = Timer();
    report.method = "pmvs";
    PatchDenseInput in;
    in.context = &ctx;
    in.plans = &plans;
    in.image_fp = image_fp;
    for (int i = 0; i < n; ++i) in.usable.push_back(problem[i].empty());
    for (int i = 0; i < n; ++i)
      if (!problem[i].empty()) {
        report.problems.push_back({views[i].name, problem[i]});
        logWarn("dense: view ", views[i].name, " skipped: ", problem[i]);
      }
    if (std::count(in.usable.begin(), in.usable.end(), 1) < 2)
      throw Error(workspace.string(), "fewer than 2 views could be processed; see the messages above");
    const PmvsOptions po = pmvsOptionsOf(opt);
    PatchDenseReport pr;
    in.run_tasks = opt.run_tasks;
    PointCloud cloud = patchDense(in, po, opt.max_cluster_views, progress.sub(0.05, 0.95), &pr);
    report.depth_maps = pr.views_used;
    report.reused = pr.reused;
    report.pmvs = pr.toJson();
    report.seconds["pmvs"] = step.seconds();
    finishCloud(cloud, workspace, opt, report, progress);
    return report;
  }

  const std::string pm_key = patchMatchKey(opt.patch_match);
  std::vector<std::string> photo_fp(n);
  for (int i = 0; i < n; ++i) {
    const auto seeds = ctx.seeds.find(views[i].image_id);
    std::string key = "photometric|" + pm_key + "|" + image_fp[i] + "|" + keyNumber(plans[i].depth_min) + "|" + keyNumber(plans[i].depth_max) +
                      "|" + std::to_string(seeds == ctx.seeds.end() ? 0 : seeds->second.size());
    for (int s : sources[i]) key += "|" + image_fp[s];
    photo_fp[i] = hexHash(fnv1a(key));
  }
  // A phase's tasks: a view each (memory: the view and its sources only).
  const auto phaseOf = [&](const nlohmann::json& plan, double weight) {
    DensePhase phase;
    phase.plan = plan;
    phase.items = plan.at("views").size();
    phase.local = [&ctx, &opt, plan](size_t k, const Progress& pr) {
      runDepthMapTask(ctx, plan, k, opt.patch_match, opt.geometric_iterations, pr);
    };
    phase.done = [&workspace, plan](size_t k) { return depthMapTaskDone(workspace, plan, k); };
    phase.output = [&workspace, plan](size_t k) {
      return depthMapPath(workspace, plan["views"][k]["name"].get<std::string>(), plan["phase"].get<std::string>());
    };
    phase.weight = weight;
    return phase;
  };
  const auto viewTask = [&](int i, const std::string& fp, const std::vector<int>& srcs) {
    return nlohmann::json{{"view", i}, {"name", views[i].name}, {"fp", fp}, {"depth_min", plans[i].depth_min},
                          {"depth_max", plans[i].depth_max}, {"sources", srcs}};
  };

  // 3. Photometric depth maps, and 4. their geometric consistency against the sources'
  // photometric maps: both phases planned now (the second reads only files the first writes).
  step = Timer();
  const double pm_share = opt.geometric_iterations > 0 ? 0.5 : 0.8;
  nlohmann::json photometric = {{"phase", "photometric"}, {"views", nlohmann::json::array()}};
  for (int i = 0; i < n; ++i)
    if (problem[i].empty()) photometric["views"].push_back(viewTask(i, photo_fp[i], sources[i]));
  for (size_t k = 0; k < photometric["views"].size(); ++k) report.reused += depthMapTaskDone(workspace, photometric, k) ? 1 : 0;
  const char* final_kind = "geometric";
  nlohmann::json geometric = {{"phase", "geometric"}, {"views", nlohmann::json::array()}};
  for (int i = 0; i < n; ++i) {
    if (!problem[i].empty()) continue;
    std::string key = "geometric|" + std::to_string(opt.geometric_iterations) + "|" + photo_fp[i];
    std::vector<int> usable;
    for (int s : sources[i]) {
      key += "|" + photo_fp[s];
      if (problem[s].empty()) usable.push_back(s);
    }
    geometric["views"].push_back(viewTask(i, hexHash(fnv1a(key)), usable));
  }
  // 5. The fusion of every view's final maps, a task of its own after the geometric phase.
  std::vector<int> done;
  for (int i = 0; i < n; ++i)
    if (problem[i].empty()) done.push_back(i);
  report.depth_maps = static_cast<int>(done.size());
  for (int i = 0; i < n; ++i)
    if (!problem[i].empty()) {
      report.problems.push_back({views[i].name, problem[i]});
      logWarn("dense: view ", views[i].name, " skipped: ", problem[i]);
    }
  if (done.size() < 2) throw Error(workspace.string(), "fewer than 2 views could be processed; see the messages above");
  const FusedCloudOptions fused_options = fusedCloudOptionsOf(opt);
  std::vector<int> slot(n, -1);
  for (size_t k = 0; k < done.size(); ++k) slot[done[k]] = static_cast<int>(k);
  nlohmann::json fusion = {{"phase", "fusion"}, {"kind", final_kind}, {"views", nlohmann::json::array()}};
  std::string fusion_key = "fusion|" + fusedCloudKey(fused_options) + "|" + final_kind;
  for (size_t k = 0; k < done.size(); ++k) {
    const int i = done[k];
    std::vector<int> srcs;
    for (int s : sources[i])
      if (slot[s] >= 0) srcs.push_back(slot[s]);
    fusion["views"].push_back({{"view", i}, {"name", views[i].name}, {"sources", srcs}});
    fusion_key += "|" + geometric["views"][k]["fp"].get<std::string>();
    for (int s : srcs) fusion_key += "," + std::to_string(s);
  }
  fusion["fp"] = hexHash(fnv1a(fusion_key));
  DensePhase fuse;
  fuse.plan = fusion;
  fuse.items = 1;
  fuse.per_task = 1;
  fuse.whole_node = true;
  fuse.weight = 0.1;
  fuse.local = [&ctx, &fused_options, fusion](size_t, const Progress& pr) { runFusionTask(ctx, fusion, fused_options, pr); };
  fuse.done = [&workspace, fusion](size_t) { return fusionTaskDone(workspace, fusion); };
  fuse.output = [&workspace](size_t) { return fusionReportPath(workspace); };
  const bool fused_before = fusionTaskDone(workspace, fusion);

  const std::vector<DensePhase> phases = {phaseOf(photometric, pm_share), phaseOf(geometric, 0.8 - pm_share), fuse};
  const Progress tasks_progress = progress.sub(0.05, 0.95);
  if (opt.run_tasks) opt.run_tasks(phases, tasks_progress);
  else runDensePhasesHere(phases, tasks_progress);
  for (const DensePhase& phase : phases)
    for (size_t k = 0; k < phase.items; ++k)
      if (!phase.done(k)) throw Error(phase.output(k).string(), "the dense task finished without writing it");

  // The fusion task's own figures (it may have run on another machine).
  const nlohmann::json fused = readJsonFile(fusionReportPath(workspace), "the fusion task's report");
  // A cloud kept from an earlier run took no time in this one.
  const double fusion_s = fused_before ? 0.0 : fused["seconds"].value("fusion", 0.0);
  const double filter_s = fused_before ? 0.0 : fused["seconds"].value("filter", 0.0);
  report.seconds["depth_maps"] = std::max(0.0, step.seconds() - fusion_s - filter_s);
  report.seconds["fusion"] = fusion_s;
  report.seconds["filter"] = filter_s;
  report.points = fused.at("points").get<size_t>();
  report.peak_memory_mb = std::max(peakMemoryMb(), fused.value("peak_memory_mb", 0.0));
  std::vector<std::string> names;
  for (int i : done) names.push_back(views[i].name);
  report.pixels = pixelVerdictReport(workspace, names);
  writeTextAtomic(workspace / "summary.json", report.toJson().dump(2) + "\n");
  progress.report(1.0, std::to_string(report.points) + " points");
  return report;
}

}  // namespace parallax
