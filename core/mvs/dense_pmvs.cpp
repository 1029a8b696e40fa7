#include "mvs/dense_pmvs.h"

#include <map>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "mvs/patch_file.h"
#include "mvs/patch_match.h"
#include "mvs/undistort.h"
#include "mvs/view_clusters.h"
#include "pipeline/task_record.h"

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

std::string optionsKey(const PmvsOptions& o) {
  return "pmvs-rev" + std::to_string(kPatchRevision) + "|" + std::to_string(o.cell_size) + "|" + std::to_string(o.window) + "|" +
         keyNumber(o.min_correlation) + "|" + keyNumber(o.seed_correlation) + "|" + std::to_string(o.min_views) + "|" + std::to_string(o.rounds) +
         "|" + keyNumber(o.max_angle_deg) + "|" + keyNumber(o.epipolar_px) + "|" + std::to_string(o.max_candidates) + "|" +
         std::to_string(static_cast<int>(o.seed_order)) + "|" + std::to_string(o.sparse_seeds) + "|" + std::to_string(o.normal_correction) +
         "|" + std::to_string(o.features.cell) + "|" + std::to_string(o.features.per_cell) + "|" + keyNumber(o.features.min_harris) + "|" +
         keyNumber(o.features.min_dog) + "|" + std::to_string(o.batch);
}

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

// PMVS on the views of one cluster; the patches come back in the views' global indices.
std::vector<Patch> runCluster(const PatchDenseInput& in, const std::vector<int>& cluster,
                              const std::vector<std::vector<int>>& point_views, const PmvsOptions& o,
                              const Progress& progress, PmvsStats* stats) {
  const std::vector<DenseView>& all = *in.views;
  std::vector<DenseView> views;
  std::vector<cv::Mat> greys;
  std::map<int, int> local;
  PmvsInput pi;
  for (int v : cluster) {
    local[v] = static_cast<int>(views.size());
    views.push_back(all[v]);
    greys.push_back(matchingImage(readUndistortedPhoto(in.workspace / "images" / all[v].name)));
    pi.depth_min.push_back((*in.plans)[v].depth_min);
    pi.depth_max.push_back((*in.plans)[v].depth_max);
  }
  pi.views = &views;
  pi.greys = &greys;
  if (o.sparse_seeds) {
    size_t k = 0;
    for (const auto& [pid, p] : in.model->points) {
      SparseSeed s{p.xyz, {}};
      for (int v : point_views[k++]) {
        auto it = local.find(v);
        if (it != local.end()) s.views.push_back(it->second);
      }
      if (s.views.size() >= 2) pi.sparse.push_back(std::move(s));
    }
  }
  PmvsResult r = runPmvs(pi, o, progress);
  addStats(*stats, r.stats);
  for (Patch& p : r.patches) {
    p.ref = cluster[p.ref];
    for (int& v : p.good) v = cluster[v];
    for (int& v : p.visible) v = cluster[v];
  }
  return std::move(r.patches);
}

}  // namespace

PointCloud patchDense(const PatchDenseInput& in, const PmvsOptions& o, int max_cluster_views, const Progress& progress,
                      PatchDenseReport* report) {
  const std::vector<DenseView>& views = *in.views;
  const int n = static_cast<int>(views.size());
  std::map<int, int> index_of;
  for (int i = 0; i < n; ++i) index_of[views[i].image_id] = i;
  // The usable views that see each sparse point, in the model's point order.
  std::vector<std::vector<int>> point_views;
  for (const auto& [pid, p] : in.model->points) {
    std::vector<int> pv;
    for (const auto& el : p.track) {
      auto it = index_of.find(el.image_id);
      if (it != index_of.end() && in.usable[it->second]) pv.push_back(it->second);
    }
    std::sort(pv.begin(), pv.end());
    pv.erase(std::unique(pv.begin(), pv.end()), pv.end());
    point_views.push_back(std::move(pv));
  }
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
  ensureWritableDir(in.workspace / "clusters");
  const std::string key = optionsKey(o);
  std::vector<std::vector<Patch>> sets;
  for (size_t k = 0; k < clusters.size(); ++k) {
    progress.check();
    const Progress sub = progress.sub(0.9 * k / clusters.size(), 0.9 * (k + 1) / clusters.size());
    const std::string name = clusterName(k);
    std::string fp_key = key;
    for (int v : clusters[k])
      fp_key += "|" + in.image_fp[v] + "|" + keyNumber((*in.plans)[v].depth_min) + "|" + keyNumber((*in.plans)[v].depth_max);
    if (o.sparse_seeds) fp_key += "|sparse" + std::to_string(in.model->points.size());
    const std::string fp = hexHash(fnv1a(fp_key));
    const fs::path file = in.workspace / "clusters" / (name + ".patch");
    const fs::path task = in.workspace / ".tasks" / ("pmvs_" + name);
    if (taskDone(task, fp) && fs::exists(file)) {
      try {
        sets.push_back(readPatchFile(file));
        ++report->reused;
        continue;
      } catch (const Error& e) {
        logWarn("dense: ", e.what(), "; reconstructing that cluster again");
      }
    }
    std::vector<Patch> patches = runCluster(in, clusters[k], point_views, o, sub, &report->stats);
    logInfo("dense: PMVS cluster ", k + 1, " of ", clusters.size(), " (", clusters[k].size(), " views): ", patches.size(), " patches");
    writePatchFile(file, patches);
    markTaskDone(task, fp);
    sets.push_back(std::move(patches));
  }
  // Cluster files of an earlier run with more clusters are not part of this result.
  for (size_t k = clusters.size(); fs::exists(in.workspace / "clusters" / (clusterName(k) + ".patch")); ++k) {
    fs::remove(in.workspace / "clusters" / (clusterName(k) + ".patch"));
    fs::remove(in.workspace / ".tasks" / ("pmvs_" + clusterName(k)));
  }
  for (const auto& s : sets) report->patches_before_merge += s.size();
  std::vector<Patch> patches = sets.size() == 1 ? std::move(sets.front()) : mergePatchSets(sets, views, o.cell_size);
  writePatchFile(in.workspace / "patches.patch", patches);
  std::vector<char> used(n, 0);
  for (const Patch& p : patches)
    for (int v : p.good) used[v] = 1;
  report->views_used = static_cast<int>(std::count(used.begin(), used.end(), 1));
  progress.report(0.95, std::to_string(patches.size()) + " patches");
  return patchesToCloud(patches, views, [&](int j) { return readUndistortedPhoto(in.workspace / "images" / views[j].name); });
}

}  // namespace parallax
