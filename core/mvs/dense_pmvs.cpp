#include "mvs/dense_pmvs.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "mvs/patch_file.h"
#include "mvs/matching_image.h"
#include "mvs/patch_match.h"
#include "mvs/undistort.h"
#include "mvs/view_clusters.h"
#include "mvs/view_mask.h"
#include "tasks/reuse_key.h"
#include "tasks/task_record.h"

namespace parallax {

namespace fs = std::filesystem;

nlohmann::json PatchDenseReport::toJson() const {
  return {{"clusters", clusters},
          {"clusters_reused", reused},
          {"features", stats.features},
          {"seed_patches", stats.seeds},
          {"sparse_seed_patches", stats.sparse_seeds},
          {"patches_after_expansion", stats.expanded},
          {"patches_after_filtering", stats.filtered},
          {"normals_corrected", stats.normals_corrected},
          {"patches_before_merge", patches_before_merge},
          {"seconds_match", stats.seconds_match},
          {"seconds_expand", stats.seconds_expand},
          {"seconds_filter", stats.seconds_filter}};
}

namespace {

// Bumped whenever the patch algorithm changes, so cluster results of an older build are not reused.
constexpr int kPatchRevision = 1;

// What a cluster's patches are made from: the options, its views' photos and depth ranges, and
// the sparse points when they seed it.
struct ClusterInputs {
  PmvsOptions options;
  std::vector<std::string> photos;
  std::vector<double> depth_min, depth_max;
  size_t sparse_points;
};


std::string clusterName(size_t k) {
  char name[32];
  std::snprintf(name, sizeof(name), "cluster_%03zu", k);
  return name;
}

void addStats(PmvsStats& total, const PmvsStats& s) {
  total.features += s.features;
  total.seeds += s.seeds;
  total.sparse_seeds += s.sparse_seeds;
  total.expanded.resize(std::max(total.expanded.size(), s.expanded.size()), 0);
  total.filtered.resize(std::max(total.filtered.size(), s.filtered.size()), 0);
  for (size_t i = 0; i < s.expanded.size(); ++i) total.expanded[i] += s.expanded[i];
  for (size_t i = 0; i < s.filtered.size(); ++i) total.filtered[i] += s.filtered[i];
  total.normals_corrected += s.normals_corrected;
  total.seconds_match += s.seconds_match;
  total.seconds_expand += s.seconds_expand;
  total.seconds_filter += s.seconds_filter;
}

nlohmann::json statsJson(const PmvsStats& s) {
  return {{"features", s.features}, {"seeds", s.seeds}, {"sparse_seeds", s.sparse_seeds}, {"expanded", s.expanded},
          {"filtered", s.filtered}, {"normals_corrected", s.normals_corrected}, {"seconds_match", s.seconds_match},
          {"seconds_expand", s.seconds_expand}, {"seconds_filter", s.seconds_filter}};
}

PmvsStats statsFrom(const nlohmann::json& j) {
  PmvsStats s;
  s.features = j.at("features").get<int>();
  s.seeds = j.at("seeds").get<int>();
  s.sparse_seeds = j.at("sparse_seeds").get<int>();
  s.expanded = j.at("expanded").get<std::vector<int>>();
  s.filtered = j.at("filtered").get<std::vector<int>>();
  s.normals_corrected = j.at("normals_corrected").get<int>();
  s.seconds_match = j.at("seconds_match").get<double>();
  s.seconds_expand = j.at("seconds_expand").get<double>();
  s.seconds_filter = j.at("seconds_filter").get<double>();
  return s;
}

fs::path statsPath(const fs::path& patch_file) { return fs::path(patch_file).replace_extension(".stats.json"); }
fs::path clusterRecord(const fs::path& workspace, const std::string& name) { return workspace / ".tasks" / ("pmvs_" + name); }

// The views of the model that see each sparse point, in the model's point order (sorted, unique).
std::vector<std::vector<int>> pointViews(const DepthMapContext& c) {
  std::map<int, int> index_of;
  for (size_t i = 0; i < c.views.size(); ++i) index_of[c.views[i].image_id] = static_cast<int>(i);
  std::vector<std::vector<int>> point_views;
  for (const auto& [pid, p] : c.model.points) {
    std::vector<int> pv;
    for (const auto& el : p.track) {
      auto it = index_of.find(el.image_id);
      if (it != index_of.end()) pv.push_back(it->second);
    }
    std::sort(pv.begin(), pv.end());
    pv.erase(std::unique(pv.begin(), pv.end()), pv.end());
    point_views.push_back(std::move(pv));
  }
  return point_views;
}

// Drops the patches whose centre a mask of one of the views that should see them (masks/NAME.png: the
// photo's own, the region's silhouette) leaves out: PMVS grows patches wherever photos agree, the
// masks say which of them to keep (one view's say is enough: near an object's outline a patch may
// fall just inside one photo's mask and well outside another's). Returns how many went.
size_t dropMaskedPatches(std::vector<Patch>& patches, const std::vector<DenseView>& views, const fs::path& workspace) {
  std::map<int, cv::Mat> masks;
  for (size_t v = 0; v < views.size(); ++v) {
    cv::Mat mask = readViewMask(workspace, views[v].name);
    if (!mask.empty()) masks[static_cast<int>(v)] = std::move(mask);
  }
  if (masks.empty()) return 0;
  const size_t before = patches.size();
  patches.erase(std::remove_if(patches.begin(), patches.end(),
                               [&](const Patch& p) {
                                 for (int v : p.visible) {
                                   const auto m = masks.find(v);
                                   if (m == masks.end()) continue;
                                   Eigen::Vector2d px;
                                   double depth;
                                   if (!views[v].project(p.centre, &px, &depth)) continue;
                                   const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
                                   if (x >= 0 && y >= 0 && x < m->second.cols && y < m->second.rows && !m->second.at<uint8_t>(y, x))
                                     return true;
                                 }
                                 return false;
                               }),
                patches.end());
  return before - patches.size();
}

}  // namespace

fs::path pmvsClusterPath(const fs::path& workspace, const nlohmann::json& plan, size_t k) {
  return workspace / "clusters" / (plan.at("clusters").at(k).at("name").get<std::string>() + ".patch");
}

bool pmvsClusterDone(const fs::path& workspace, const nlohmann::json& plan, size_t k) {
  const auto& c = plan.at("clusters").at(k);
  const fs::path file = pmvsClusterPath(workspace, plan, k);
  return taskDone(clusterRecord(workspace, c.at("name").get<std::string>()), c.at("fp").get<std::string>()) && fs::exists(file) &&
         fs::exists(statsPath(file));
}

// PMVS on the views of one cluster; the patches are written in the views' global indices.
void runPmvsClusterTask(const DepthMapContext& ctx, const nlohmann::json& plan, size_t k, const PmvsOptions& o,
                        const Progress& progress) {
  const auto& c = plan.at("clusters").at(k);
  const std::vector<int> cluster = c.at("views").get<std::vector<int>>();
  const std::vector<double> depth_min = c.at("depth_min").get<std::vector<double>>(), depth_max = c.at("depth_max").get<std::vector<double>>();
  if (depth_min.size() != cluster.size() || depth_max.size() != cluster.size())
    throw Error("PMVS plan", "cluster " + std::to_string(k) + " has " + std::to_string(cluster.size()) + " views but " +
                                 std::to_string(depth_min.size()) + " depth ranges");
  std::vector<DenseView> views;
  std::vector<cv::Mat> greys;
  std::map<int, int> local;
  PmvsInput pi;
  for (size_t j = 0; j < cluster.size(); ++j) {
    const int v = cluster[j];
    if (v < 0 || static_cast<size_t>(v) >= ctx.views.size())
      throw Error("PMVS plan", "cluster " + std::to_string(k) + " names view " + std::to_string(v) + ", not in " + (ctx.workspace / "sparse").string());
    local[v] = static_cast<int>(views.size());
    views.push_back(ctx.views[v]);
    greys.push_back(matchingImage(readLuminance(luminancePath(ctx.workspace, ctx.views[v].name))).grey);
    pi.depth_min.push_back(depth_min[j]);
    pi.depth_max.push_back(depth_max[j]);
  }
  pi.views = &views;
  pi.greys = &greys;
  if (plan.at("sparse_seeds").get<bool>()) {
    const auto point_views = pointViews(ctx);
    size_t i = 0;
    for (const auto& [pid, p] : ctx.model.points) {
      SparseSeed s{p.xyz, {}};
      for (int v : point_views[i++]) {
        auto it = local.find(v);
        if (it != local.end()) s.views.push_back(it->second);
      }
      if (s.views.size() >= 2) pi.sparse.push_back(std::move(s));
    }
  }
  PmvsResult r = runPmvs(pi, o, progress);
  for (Patch& p : r.patches) {
    p.ref = cluster[p.ref];
    for (int& v : p.good) v = cluster[v];
    for (int& v : p.visible) v = cluster[v];
  }
  const fs::path file = pmvsClusterPath(ctx.workspace, plan, k);
  logInfo("dense: PMVS cluster ", k + 1, " of ", plan.at("clusters").size(), " (", cluster.size(), " views): ", r.patches.size(), " patches");
  writeTextAtomic(statsPath(file), statsJson(r.stats).dump() + "\n");
  writePatchFile(file, r.patches);
  markTaskDone(clusterRecord(ctx.workspace, c.at("name").get<std::string>()), c.at("fp").get<std::string>());
}

PointCloud patchDense(const PatchDenseInput& in, const PmvsOptions& o, int max_cluster_views, const Progress& progress,
                      PatchDenseReport* report) {
  const DepthMapContext& ctx = *in.context;
  const std::vector<DenseView>& views = ctx.views;
  const int n = static_cast<int>(views.size());
  // The usable views that see each sparse point, in the model's point order.
  std::vector<std::vector<int>> point_views = pointViews(ctx);
  for (auto& pv : point_views) pv.erase(std::remove_if(pv.begin(), pv.end(), [&](int v) { return !in.usable[v]; }), pv.end());
  std::vector<int> usable;
  for (int i = 0; i < n; ++i)
    if (in.usable[i]) usable.push_back(i);
  std::vector<std::vector<int>> clusters{usable};
  if (max_cluster_views > 0 && static_cast<int>(usable.size()) > max_cluster_views) {
    std::map<int, int> slot;
    for (size_t k = 0; k < usable.size(); ++k) slot[usable[k]] = static_cast<int>(k);
    std::vector<std::vector<int>> local_points;
    for (const auto& pv : point_views) {
      std::vector<int> lp;
      for (int v : pv) lp.push_back(slot.at(v));
      if (lp.size() >= 2) local_points.push_back(std::move(lp));
    }
    // Known cameras and no sparse points: each view and its best source views stand in for the
    // points they would share, so clusters keep neighbouring photos together.
    if (local_points.empty())
      for (int v : usable) {
        std::vector<int> group{slot.at(v)};
        for (int s : (*in.plans)[v].sources)
          if (in.usable[s] && group.size() < 3) group.push_back(slot.at(s));
        if (group.size() >= 2)
          for (int k = 0; k < 10; ++k) local_points.push_back(group);
      }
    ViewClusterOptions co;
    co.max_views = max_cluster_views;
    co.min_views = std::min(o.min_views, max_cluster_views);
    const ViewClusters vc = clusterViews(local_points, static_cast<int>(usable.size()), co);
    clusters.clear();
    for (const auto& c : vc.clusters) {
      std::vector<int> g;
      for (int k : c) g.push_back(usable[k]);
      clusters.push_back(std::move(g));
    }
  }
  report->clusters = static_cast<int>(clusters.size());
  ensureWritableDir(ctx.workspace / "clusters");

  // The plan: each cluster's views, their depth ranges, and the fingerprint of all that goes in.
  nlohmann::json plan = {{"phase", "pmvs"}, {"sparse_seeds", o.sparse_seeds}, {"clusters", nlohmann::json::array()}};
  for (size_t k = 0; k < clusters.size(); ++k) {
    ClusterInputs inputs{o, {}, {}, {}, o.sparse_seeds ? ctx.model.points.size() : 0};
    for (int v : clusters[k]) {
      inputs.photos.push_back(in.image_fp[v]);
      inputs.depth_min.push_back((*in.plans)[v].depth_min);
      inputs.depth_max.push_back((*in.plans)[v].depth_max);
    }
    const std::string fp = reuseFingerprint("pmvs", kPatchRevision, inputs);
    plan["clusters"].push_back(
        {{"name", clusterName(k)}, {"fp", fp}, {"views", clusters[k]}, {"depth_min", inputs.depth_min}, {"depth_max", inputs.depth_max}});
  }
  DensePhase phase;
  phase.plan = plan;
  phase.items = clusters.size();
  phase.local = [&ctx, &o, plan](size_t k, const Progress& p) { runPmvsClusterTask(ctx, plan, k, o, p); };
  phase.done = [&ctx, plan](size_t k) { return pmvsClusterDone(ctx.workspace, plan, k); };
  phase.output = [&ctx, plan](size_t k) { return pmvsClusterPath(ctx.workspace, plan, k); };
  phase.per_task = 1;  // a cluster is sized to fit one machine: one per task
  for (size_t k = 0; k < clusters.size(); ++k) report->reused += phase.done(k) ? 1 : 0;
  const Progress clusters_progress = progress.sub(0.0, 0.9);
  if (in.run_tasks) in.run_tasks({phase}, clusters_progress);
  else runDensePhasesHere({phase}, clusters_progress);

  std::vector<std::vector<Patch>> sets;
  // A cluster's patches and statistics, both read before either is kept.
  const auto gather = [&](const fs::path& file) {
    std::vector<Patch> patches = readPatchFile(file);
    const PmvsStats stats = statsFrom(readJsonFile(statsPath(file), "not PMVS cluster statistics"));
    sets.push_back(std::move(patches));
    addStats(report->stats, stats);
  };
  for (size_t k = 0; k < clusters.size(); ++k) {
    const fs::path file = phase.output(k);
    if (!phase.done(k)) throw Error(file.string(), "the PMVS cluster's task finished without writing it");
    try {
      gather(file);
    } catch (const std::exception& e) {
      // A damaged file an earlier run left: that cluster again, here.
      logWarn("dense: ", e.what(), "; reconstructing that cluster again");
      phase.local(k, progress.sub(0.9, 0.9));
      gather(file);
      if (report->reused > 0) --report->reused;
    }
  }
  // Cluster files of an earlier run with more clusters are not part of this result.
  for (size_t k = clusters.size(); fs::exists(ctx.workspace / "clusters" / (clusterName(k) + ".patch")); ++k) {
    const fs::path file = ctx.workspace / "clusters" / (clusterName(k) + ".patch");
    fs::remove(file);
    fs::remove(statsPath(file));
    fs::remove(clusterRecord(ctx.workspace, clusterName(k)));
  }
  for (const auto& s : sets) report->patches_before_merge += s.size();
  std::vector<Patch> patches = sets.size() == 1 ? std::move(sets.front()) : mergePatchSets(sets, views, o.cell_size);
  if (const size_t masked = dropMaskedPatches(patches, views, ctx.workspace))
    logInfo("dense: ", masked, " PMVS patches dropped where their photo's mask or the region leaves them out");
  writePatchFile(ctx.workspace / "patches.patch", patches);
  std::vector<char> used(n, 0);
  for (const Patch& p : patches)
    for (int v : p.good) used[v] = 1;
  report->views_used = static_cast<int>(std::count(used.begin(), used.end(), 1));
  progress.report(0.95, std::to_string(patches.size()) + " patches");
  return patchesToCloud(patches, views, [&](int j) { return readUndistortedPhoto(ctx.workspace / "images" / views[j].name); });
}

}  // namespace parallax
