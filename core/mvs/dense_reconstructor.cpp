#include "mvs/dense_reconstructor.h"

#include <sys/resource.h>

#include <algorithm>
#include <map>
#include <mutex>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/option_check.h"
#include "base/thread_pool.h"
#include "base/timer.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "mvs/dense_pmvs.h"
#include "mvs/depth_map_tasks.h"
#include "mvs/undistort.h"
#include "mvs/view_mask.h"
#include "io/image_codec.h"
#include "io/photo_masks.h"
#include "tasks/reuse_key.h"
#include "tasks/task_record.h"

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


// Bumped whenever the depth-map algorithm changes, so depth maps of an older build are not reused.
constexpr int kDepthMapRevision = 3;
// Bumped whenever undistortion changes what it writes (the luminance beside the photo, for one).
constexpr int kUndistortRevision = 1;
// Pixels beyond the box's silhouette still matched: its corners are rounded to whole pixels.
constexpr int kSilhouetteMarginPx = 2;

// What an undistorted photo and its luminance are made from.
struct UndistortInputs {
  std::string photo;  // fileStamp
  std::string camera_model;
  std::vector<double> camera_params;
  DenseView view;  // the undistorted camera
};

// What a view's photometric maps are made from: its photo, its sources' photos, its depth range,
// its seeds, the pixels it may match and the PatchMatch options.
struct PhotometricInputs {
  PatchMatchOptions options;
  std::string photo;  // the undistorted photo's fingerprint
  double depth_min, depth_max;
  size_t seeds;
  std::vector<std::string> source_photos;
  std::string mask;  // what the view's mask is made from (empty: every pixel)
};

// What a view's geometric maps are made from: its photometric maps and its sources'.
struct GeometricInputs {
  int iterations;
  std::string maps;  // the photometric task's fingerprint
  std::vector<std::string> source_maps;
};

// What the fused cloud is made from: every fused view's final maps and the sources it checks.
struct FusionInputs {
  FusedCloudOptions options;
  std::string final_kind;
  std::vector<std::string> view_maps;
  std::vector<std::vector<int>> view_sources;
};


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
  if (options.roi != "off" && options.roi != "auto") {  // auto: the dense stage turns it into a file first
    o.use_region = true;
    o.region = OrientedBox::fromJson(readJsonFile(options.roi, "region of interest"), options.roi);
  }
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

namespace {

// One call of reconstructDense, as named steps sharing the views, their problems and their sources.
class DenseRun {
 public:
  DenseRun(const Reconstruction& sparse, const fs::path& image_dir, const fs::path& workspace, const DenseOptions& opt,
           const Progress& progress)
      : sparse_(sparse), image_dir_(image_dir), ws_{workspace}, opt_(opt), progress_(progress) {}

  DenseReport run() {
    if (sparse_.numRegistered() < 2)
      throw Error(ws_.root.string(), "dense reconstruction needs at least 2 registered cameras (this model has " +
                                         std::to_string(sparse_.numRegistered()) + "): run sfm or import known cameras first");
    for (const char* sub : {"images", "sparse", "stereo/depth_maps", "stereo/normal_maps", ".tasks"}) ensureWritableDir(ws_.root / sub);
    Timer step;
    undistortPhotos();
    report_.seconds["undistort"] = step.seconds();
    progress_.report(0.05, "undistorted " + std::to_string(n_) + " images");
    loadWorkspace();
    chooseSources();
    limitViews();
    writeStereoConfigs();
    return opt_.method == DenseMethod::Pmvs ? patchDenseCloud() : depthMapCloud();
  }

 private:
  // Undistortion, one task per image; a photo that has gone or cannot be read is a problem of its
  // view (and no source for the others).
  void undistortPhotos() {
    const Reconstruction model = undistortedModel(sparse_, opt_.max_image_size);
    views_ = denseViewsOf(model);
    n_ = static_cast<int>(views_.size());
    report_.views = n_;
    problem_.assign(n_, std::string());
    photo_ok_.assign(n_, 1);
    image_fp_.assign(n_, std::string());
    std::mutex mu;
    ThreadPool::global().parallelFor(n_, [&](size_t i) {
      progress_.check();
      const Image& img = model.images.at(views_[i].image_id);
      const Camera& src = sparse_.cameras.at(sparse_.images.at(img.image_id).camera_id);
      const Camera& dst = model.cameras.at(img.image_id);
      const fs::path in = image_dir_ / img.name, out = ws_.images() / img.name;
      const UndistortInputs inputs{fileStamp(in), cameraModelName(src.model), src.params, views_[i]};
      const std::string fp = reuseFingerprint("undistort", kUndistortRevision, inputs);
      image_fp_[i] = fp;
      const auto fail = [&](const std::string& why) {
        std::lock_guard<std::mutex> lock(mu);
        problem_[i] = why;
        photo_ok_[i] = 0;
      };
      if (!fs::exists(in)) return fail("its photo " + in.string() + " has gone (moved or deleted)");
      const fs::path luminance = luminancePath(ws_.root, img.name);
      if (taskDone(ws_.task(img.name, "undistort"), fp) && fs::exists(out) && fs::exists(luminance)) return;
      try {
        undistortImage(src, dst, in, out, luminance);
      } catch (const Error& e) {
        return fail(e.what());
      }
      markTaskDone(ws_.task(img.name, "undistort"), fp);
    });
    writeColmapText(model, ws_.root / "sparse");
  }

  // Everything from here on reads the model back from the workspace, as a cluster's job does, so
  // the depth maps are the same wherever they are computed.
  void loadWorkspace() {
    ctx_ = loadDepthMapContext(ws_.root);
    bool same_views = ctx_.views.size() == views_.size();
    for (size_t i = 0; same_views && i < views_.size(); ++i) same_views = ctx_.views[i].name == views_[i].name;
    if (!same_views) throw Error((ws_.root / "sparse").string(), "does not hold the views just written (changed by another program?)");
    views_ = ctx_.views;
  }

  // Source views and depth ranges; a source whose photo is unusable is dropped from its references' lists.
  void chooseSources() {
    plans_ = planViews(ctx_.model, views_, opt_.views);
    for (int i = 0; i < n_; ++i)
      if (problem_[i].empty() && !plans_[i].problem.empty()) problem_[i] = plans_[i].problem;
    sources_.assign(n_, {});
    for (int i = 0; i < n_; ++i)
      for (int s : plans_[i].sources)
        if (photo_ok_[s]) sources_[i].push_back(s);
    for (int i = 0; i < n_; ++i)
      if (problem_[i].empty() && sources_[i].empty()) problem_[i] = "none of its source views could be read";
  }

  // Which pixels each view may match (masks/NAME.png): those inside the region of interest's
  // silhouette (dense.roi a box file; the view's depth range is narrowed to the box's too) and white
  // in the photo's own mask, so that no work goes to the room around the object. A view that does
  // not see the box is left out.
  void limitViews() {
    mask_.assign(n_, std::string());
    mask_fp_.assign(n_, std::string());
    fs::remove_all(viewMaskDir(ws_.root));  // an earlier run's; the texture reads what is there
    const bool boxed = opt_.roi != "off" && opt_.roi != "auto";
    if (!boxed && opt_.photo_masks.empty()) return;
    std::vector<cv::Mat> masks(n_);
    std::string made_of;
    if (boxed) {
      const OrientedBox box = OrientedBox::fromJson(readJsonFile(opt_.roi, "region of interest"), opt_.roi);
      masks = boxSilhouettes(box);
      if (opt_.cut_background) cutFromBackgrounds(&masks);
      made_of = box.toJson().dump() + (opt_.cut_background ? "|cut" : "");
    }
    for (int i = 0; i < n_; ++i) {
      if (!problem_[i].empty()) continue;
      cv::Mat mask = masks[i];
      std::string view_made_of = made_of;
      const auto user = opt_.photo_masks.find(views_[i].name);
      const cv::Mat photo_mask = user == opt_.photo_masks.end() ? cv::Mat() : undistortedPhotoMask(views_[i], user->second);
      if (!photo_mask.empty()) {
        mask = mask.empty() ? photo_mask : (mask & photo_mask);
        view_made_of += "|" + user->second + ":" + fileStamp(user->second);
      }
      if (mask.empty()) continue;
      const fs::path file = viewMaskPath(ws_.root, views_[i].name);
      const fs::path tmp = file.parent_path() / ("." + file.filename().string() + ".tmp.png");
      ensureWritableDir(file.parent_path());
      writeImage(tmp, mask);
      commitAtomic(tmp, file);
      mask_[i] = fs::relative(file, ws_.root).generic_string();
      mask_fp_[i] = view_made_of;
    }
  }

  // Each usable view's depth range narrowed to the box and its silhouette of the box (empty where
  // the box reaches behind the camera); a view that does not see the box is left out.
  std::vector<cv::Mat> boxSilhouettes(const OrientedBox& box) {
    std::vector<cv::Mat> silhouettes(n_);
    int seeing = 0, usable = 0;
    for (int i = 0; i < n_; ++i) {
      if (!problem_[i].empty()) continue;
      ++usable;
      if (!clipDepthRangeToBox(views_[i], box, &plans_[i].depth_min, &plans_[i].depth_max)) {
        problem_[i] = "it does not see the region of interest";
        continue;
      }
      ++seeing;
      silhouettes[i] = boxSilhouette(views_[i], box, kSilhouetteMarginPx);
    }
    if (usable > 0 && seeing == 0)
      throw Error(opt_.roi, "no photo sees this region of interest (a box set in the wrong place? dense.roi auto finds one)");
    return silhouettes;
  }

  // Each silhouette narrowed to the object by a cut against the background (the undistorted
  // photo's colours), one task per view. A view that cannot be cut keeps its silhouette, named in
  // the log.
  void cutFromBackgrounds(std::vector<cv::Mat>* silhouettes) const {
    ThreadPool::global().parallelFor(n_, [&](size_t i) {
      progress_.check();
      cv::Mat& mask = (*silhouettes)[i];
      if (!problem_[i].empty() || mask.empty()) return;
      bool cut = false;
      try {
        mask = cutBackground(readImage(ws_.images() / views_[i].name, ImageMode::Colour), mask, &cut);
      } catch (const Error& e) {
        logWarn("dense: ", views_[i].name, " not cut from its background: ", e.what());
        return;
      }
      if (!cut) logWarn("dense: ", views_[i].name, " not cut from its background (the cut kept almost nothing of the box's outline)");
    });
  }

  // The user's mask of a view's photo at the dense resolution; none (named in the log) where it
  // cannot be used.
  cv::Mat undistortedPhotoMask(const DenseView& view, const std::string& file) const {
    const Camera& src = sparse_.cameras.at(sparse_.images.at(view.image_id).camera_id);
    try {
      return undistortMask(src, ctx_.model.cameras.at(view.image_id), readPhotoMask(file, src.width, src.height));
    } catch (const Error& e) {
      logWarn("dense: mask not used for ", view.name, ": ", e.what());
      return cv::Mat();
    }
  }

  // COLMAP's patch-match.cfg and fusion.cfg, so that its own tools read the workspace.
  void writeStereoConfigs() const {
    std::string pm_cfg, fusion_cfg;
    for (int i = 0; i < n_; ++i) {
      if (!problem_[i].empty()) continue;
      std::string list;
      for (int s : sources_[i]) list += (list.empty() ? "" : ", ") + views_[s].name;
      pm_cfg += views_[i].name + "\n" + list + "\n";
      fusion_cfg += views_[i].name + "\n";
    }
    writeTextAtomic(ws_.root / "stereo" / "patch-match.cfg", pm_cfg);
    writeTextAtomic(ws_.root / "stereo" / "fusion.cfg", fusion_cfg);
  }

  // The views that cannot be processed, in the report and the log; throws when fewer than 2 remain.
  std::vector<int> usableViews() {
    std::vector<int> usable;
    for (int i = 0; i < n_; ++i) {
      if (problem_[i].empty()) {
        usable.push_back(i);
        continue;
      }
      report_.problems.push_back({views_[i].name, problem_[i]});
      logWarn("dense: view ", views_[i].name, " skipped: ", problem_[i]);
    }
    if (usable.size() < 2) throw Error(ws_.root.string(), "fewer than 2 views could be processed; see the messages above");
    return usable;
  }

  DenseReport patchDenseCloud() {
    Timer step;
    report_.method = "pmvs";
    PatchDenseInput in;
    in.context = &ctx_;
    in.plans = &plans_;
    in.image_fp = image_fp_;
    for (int i = 0; i < n_; ++i) in.usable.push_back(problem_[i].empty());
    usableViews();
    in.run_tasks = opt_.run_tasks;
    PatchDenseReport pr;
    PointCloud cloud = patchDense(in, pmvsOptionsOf(opt_), opt_.max_cluster_views, progress_.sub(0.05, 0.95), &pr);
    report_.depth_maps = pr.views_used;
    report_.reused = pr.reused;
    report_.pmvs = pr.toJson();
    report_.seconds["pmvs"] = step.seconds();
    finishCloud(cloud, ws_.root, opt_, report_, progress_);
    return report_;
  }

  nlohmann::json viewTask(int i, const std::string& fp, const std::vector<int>& srcs) const {
    nlohmann::json t{{"view", i}, {"name", views_[i].name}, {"fp", fp}, {"depth_min", plans_[i].depth_min},
                     {"depth_max", plans_[i].depth_max}, {"sources", srcs}};
    if (!mask_[i].empty()) t["mask"] = mask_[i];
    return t;
  }

  // A view's photometric maps are valid for its photo, its sources' photos, its depth range, its
  // seeds and the PatchMatch options.
  std::vector<std::string> photometricFingerprints() const {
    std::vector<std::string> fp(n_);
    for (int i = 0; i < n_; ++i) {
      const auto seeds = ctx_.seeds.find(views_[i].image_id);
      PhotometricInputs inputs{opt_.patch_match, image_fp_[i], plans_[i].depth_min, plans_[i].depth_max,
                               seeds == ctx_.seeds.end() ? 0 : seeds->second.size(), {}, mask_fp_[i]};
      for (int s : sources_[i]) inputs.source_photos.push_back(image_fp_[s]);
      fp[i] = reuseFingerprint("photometric", kDepthMapRevision, inputs);
    }
    return fp;
  }

  // The photometric depth maps, and their geometric consistency against the sources' photometric
  // maps: both phases planned now (the second reads only files the first writes).
  nlohmann::json photometricPlan(const std::vector<std::string>& fp) const {
    nlohmann::json plan = {{"phase", "photometric"}, {"views", nlohmann::json::array()}};
    for (int i = 0; i < n_; ++i)
      if (problem_[i].empty()) plan["views"].push_back(viewTask(i, fp[i], sources_[i]));
    return plan;
  }

  nlohmann::json geometricPlan(const std::vector<std::string>& fp) const {
    nlohmann::json plan = {{"phase", "geometric"}, {"views", nlohmann::json::array()}};
    for (int i = 0; i < n_; ++i) {
      if (!problem_[i].empty()) continue;
      GeometricInputs inputs{opt_.geometric_iterations, fp[i], {}};
      std::vector<int> usable;
      for (int s : sources_[i]) {
        inputs.source_maps.push_back(fp[s]);
        if (problem_[s].empty()) usable.push_back(s);
      }
      plan["views"].push_back(viewTask(i, reuseFingerprint("geometric", kDepthMapRevision, inputs), usable));
    }
    return plan;
  }

  // A phase's tasks: a view each (memory: the view and its sources only).
  DensePhase depthPhase(const nlohmann::json& plan, double weight) const {
    DensePhase phase;
    phase.plan = plan;
    phase.items = plan.at("views").size();
    const DepthMapContext& ctx = ctx_;
    const DenseOptions& opt = opt_;
    const fs::path& workspace = ws_.root;
    phase.local = [&ctx, &opt, plan](size_t k, const Progress& pr) {
      runDepthMapTask(ctx, plan, k, opt.patch_match, opt.geometric_iterations, pr);
    };
    phase.done = [&workspace, plan](size_t k) { return depthMapTaskDone(workspace, plan, k); };
    phase.output = [&workspace, plan](size_t k) {
      return depthMapPath(workspace, plan["views"][k]["name"].get<std::string>(), plan["phase"].get<std::string>());
    };
    phase.weight = weight;
    return phase;
  }

  // The fusion of every usable view's final maps, a task of its own after the geometric phase.
  DensePhase fusionPhase(const std::vector<int>& done, const nlohmann::json& geometric) const {
    const char* final_kind = "geometric";
    std::vector<int> slot(n_, -1);
    for (size_t k = 0; k < done.size(); ++k) slot[done[k]] = static_cast<int>(k);
    nlohmann::json fusion = {{"phase", "fusion"}, {"kind", final_kind}, {"views", nlohmann::json::array()}};
    FusionInputs inputs{fused_options_, final_kind, {}, {}};
    for (size_t k = 0; k < done.size(); ++k) {
      const int i = done[k];
      std::vector<int> srcs;
      for (int s : sources_[i])
        if (slot[s] >= 0) srcs.push_back(slot[s]);
      fusion["views"].push_back({{"view", i}, {"name", views_[i].name}, {"sources", srcs}});
      inputs.view_maps.push_back(geometric["views"][k]["fp"].get<std::string>());
      inputs.view_sources.push_back(srcs);
    }
    fusion["fp"] = reuseFingerprint("fusion", 0, inputs);
    DensePhase fuse;
    fuse.plan = fusion;
    fuse.items = 1;
    fuse.per_task = 1;
    fuse.whole_node = true;
    fuse.weight = 0.1;
    const DepthMapContext& ctx = ctx_;
    const FusedCloudOptions& fused_options = fused_options_;
    const fs::path& workspace = ws_.root;
    fuse.local = [&ctx, &fused_options, fusion](size_t, const Progress& pr) { runFusionTask(ctx, fusion, fused_options, pr); };
    fuse.done = [&workspace, fusion](size_t) { return fusionTaskDone(workspace, fusion); };
    fuse.output = [&workspace](size_t) { return fusionReportPath(workspace); };
    return fuse;
  }

  DenseReport depthMapCloud() {
    Timer step;
    const std::vector<std::string> fp = photometricFingerprints();
    const double pm_share = opt_.geometric_iterations > 0 ? 0.5 : 0.8;
    const nlohmann::json photometric = photometricPlan(fp), geometric = geometricPlan(fp);
    for (size_t k = 0; k < photometric["views"].size(); ++k) report_.reused += depthMapTaskDone(ws_.root, photometric, k) ? 1 : 0;
    const std::vector<int> done = usableViews();
    report_.depth_maps = static_cast<int>(done.size());
    fused_options_ = fusedCloudOptionsOf(opt_);
    const DensePhase fuse = fusionPhase(done, geometric);
    const bool fused_before = fuse.done(0);
    const std::vector<DensePhase> phases = {depthPhase(photometric, pm_share), depthPhase(geometric, 0.8 - pm_share), fuse};
    const Progress tasks_progress = progress_.sub(0.05, 0.95);
    if (opt_.run_tasks) opt_.run_tasks(phases, tasks_progress);
    else runDensePhasesHere(phases, tasks_progress);
    for (const DensePhase& phase : phases)
      for (size_t k = 0; k < phase.items; ++k)
        if (!phase.done(k)) throw Error(phase.output(k).string(), "the dense task finished without writing it");
    reportFusion(fused_before, step.seconds());
    std::vector<std::string> names;
    for (int i : done) names.push_back(views_[i].name);
    report_.pixels = pixelVerdictReport(ws_.root, names);
    writeTextAtomic(ws_.root / "summary.json", report_.toJson().dump(2) + "\n");
    progress_.report(1.0, std::to_string(report_.points) + " points");
    return report_;
  }

  // The fusion task's own figures (it may have run on another machine); a cloud kept from an
  // earlier run took no time in this one.
  void reportFusion(bool fused_before, double tasks_seconds) {
    const nlohmann::json fused = readJsonFile(fusionReportPath(ws_.root), "the fusion task's report");
    const double fusion_s = fused_before ? 0.0 : fused["seconds"].value("fusion", 0.0);
    const double filter_s = fused_before ? 0.0 : fused["seconds"].value("filter", 0.0);
    report_.seconds["depth_maps"] = std::max(0.0, tasks_seconds - fusion_s - filter_s);
    report_.seconds["fusion"] = fusion_s;
    report_.seconds["filter"] = filter_s;
    report_.points = fused.at("points").get<size_t>();
    report_.peak_memory_mb = std::max(peakMemoryMb(), fused.value("peak_memory_mb", 0.0));
  }

  const Reconstruction& sparse_;
  const fs::path image_dir_;
  const Workspace ws_;
  const DenseOptions& opt_;
  const Progress& progress_;
  DenseReport report_;
  std::vector<DenseView> views_;
  int n_ = 0;
  std::vector<std::string> problem_;   // why a view cannot be processed (empty: it can)
  std::vector<char> photo_ok_;         // the undistorted photo exists (it can serve as a source)
  std::vector<std::string> image_fp_;  // the undistorted photo's fingerprint
  DepthMapContext ctx_;
  std::vector<ViewPlan> plans_;
  std::vector<std::vector<int>> sources_;
  std::vector<std::string> mask_;     // the view's mask in the workspace (empty: none)
  std::vector<std::string> mask_fp_;  // what it is made from
  FusedCloudOptions fused_options_;
};

}  // namespace

DenseReport reconstructDense(const Reconstruction& sparse, const fs::path& image_dir, const fs::path& workspace,
                             const DenseOptions& opt, const Progress& progress) {
  return DenseRun(sparse, image_dir, workspace, opt, progress).run();
}

void DenseOptions::check() const {
  requireAtLeast("dense.max_image_size", max_image_size, 16);
  requireAtLeast("dense.geometric_iterations", geometric_iterations, 0);
  requireAtLeast("dense.max_cluster_views", max_cluster_views, 0);
  patch_match.check();
  fusedCloudOptionsOf(*this).check();
  if (method == DenseMethod::Pmvs) pmvsOptionsOf(*this).check();
}

}  // namespace parallax
