// dense: PatchMatch depth and normal maps for every registered view, geometric consistency, and
// fusion into dense/fused.ply, in COLMAP's workspace layout (see mvs/dense_reconstructor.h); or,
// with method pmvs, PMVS patches (mvs/pmvs.h), view cluster by view cluster (mvs/dense_pmvs.h).
// Depth maps, the fusion and clusters are tasks kept across runs, so a cancelled or killed run resumes.
#include "base/error.h"
#include "base/log.h"
#include "io/model_io.h"
#include "mvs/dense_pmvs.h"
#include "mvs/dense_reconstructor.h"
#include "mvs/depth_map_tasks.h"
#include "mvs/fusion_task.h"
#include "mvs/region_of_interest.h"
#include "base/atomic_file.h"
#include "pipeline/executor.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

namespace fs = std::filesystem;

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
const BoundSchema<DenseOptions>& bound() {
  static const BoundSchema<DenseOptions> s = [] {
    using O = DenseOptions;
    using PM = PatchMatchOptions;
    using F = FusionOptions;
    using PV = PmvsOptions;
    BoundSchema<O> b("dense", "Dense cloud");
    b.addChoice(&O::method, "method", "Dense method",
                "patchmatch: a depth map per photo, fused (denser, the default); pmvs: patches grown from matched features (PMVS)",
                {{"patchmatch", DenseMethod::PatchMatch, "Depth maps (PatchMatch, densest)"}, {"pmvs", DenseMethod::Pmvs, "Grown patches (PMVS, quicker)"}});
    b.add(&O::max_image_size, "max_image_size", "Largest photo size for dense points",
          "photos are scaled so their long side is at most this for dense matching (larger: more points, slower)")
        .range(200, 8000).units("px").presets(1000, 2400);
    b.add(member(&O::views, &ViewSelectionOptions::max_sources), "max_sources", "Photos compared with each photo",
          "other photos each depth map is matched against")
        .range(1, 16).units("views");
    b.add(member(&O::patch_match, &PM::iterations), "iterations", "Refinement rounds", "PatchMatch propagation and refinement rounds")
        .range(1, 12).presets(2, 4);
    b.add(&O::geometric_iterations, "geometric_iterations", "Rounds checking neighbouring depth maps",
          "rounds that also ask the neighbouring depth maps to agree (0: photometric only)")
        .more().range(0, 5).presets(1, 2);
    b.add(member(&O::patch_match, &PM::window_radius), "window_radius", "Matching window half size", "half size of the matching window")
        .more().range(1, 5).units("px");
    b.add(member(&O::patch_match, &PM::window_step), "window_step", "Matching window sampling step",
          "sample every this many pixels of the window (2: four times faster than 1)")
        .more().range(1, 5).units("px");
    b.add(member(&O::patch_match, &PM::max_cost), "max_cost", "Largest matching cost kept",
          "depths whose matching cost (1 - correlation) stays above this are dropped")
        .more().range(0.05, 1.5);
    b.add(member(&O::fusion, &F::min_views), "min_views", "Photos that must agree on a point", "a point is kept when at least this many depth maps agree on it")
        .range(2, 20).units("views");
    b.add(member(&O::fusion, &F::max_depth_error), "max_depth_error", "Largest depth disagreement", "depths agree when they differ by less than this share")
        .more().range(0.0005, 0.2);
    b.add(member(&O::fusion, &F::max_normal_deg), "max_normal_deg", "Largest normal disagreement", "normals agree when they differ by less than this angle")
        .more().range(1.0, 90.0).units("deg");
    b.add(member(&O::fusion, &F::max_reproj_px), "max_reproj_px", "Largest reprojection disagreement", "a point agrees when it reprojects within this distance")
        .more().range(0.25, 10.0).units("px");
    b.add(&O::outlier_std, "outlier_std", "Drop stray points", "drop points far from their neighbours (by this many standard deviations; 0: off)")
        .more().range(0.0, 10.0).units("std");
    b.add(&O::voxel_size, "voxel_size", "Thin the cloud to one point per cube", "keep one point per cube of this size (0: off)")
        .more().range(0.0, 1e9).units("scene units");
    b.add(member(&O::pmvs, &PV::cell_size), "pmvs_cell_size", "Patch spacing (PMVS)",
          "PMVS: one patch per cell of this many pixels in each photo (smaller: denser, slower)")
        .more().range(1, 8).units("px");
    b.add(member(&O::pmvs, &PV::window), "pmvs_window", "Patch size (PMVS)", "PMVS: side of the square compared between photos (odd)")
        .more().range(3, 11).units("px");
    b.add(member(&O::pmvs, &PV::min_correlation), "pmvs_min_correlation", "Least patch match (PMVS)",
          "PMVS: a photo counts as seeing a patch when their correlation is at least this")
        .more().range(0.1, 0.99);
    b.add(member(&O::pmvs, &PV::rounds), "pmvs_rounds", "Grow and filter rounds (PMVS)", "PMVS: rounds of growing patches into empty cells, then filtering")
        .more().range(1, 8);
    b.addChoice(member(&O::pmvs, &PV::seed_order), "pmvs_seed_order", "Seed candidates tried by (PMVS)",
                "PMVS: depth: along the photo's viewing axis (PMVS); distance: straight-line distance from the camera (the garden paper)",
                {{"depth", SeedOrder::Depth, "Depth along the view"}, {"distance", SeedOrder::Distance, "Distance from the camera"}})
        .more();
    b.add(member(&O::pmvs, &PV::sparse_seeds), "pmvs_sparse_seeds", "Seed from sparse points too (PMVS)",
          "PMVS: also start patches at the sparse model's points, where few corners are found (weak texture)")
        .more();
    b.add(member(&O::pmvs, &PV::normal_correction), "pmvs_normal_correction", "Correct patch normals (PMVS)",
          "PMVS: tilt each patch to the plane through its neighbours when it matches as well (the garden paper)")
        .more();
    b.add(&O::max_cluster_views, "max_cluster_views", "Photos per cluster (PMVS)",
          "PMVS: split large photo sets into clusters of at most this many photos, densified one by one (0: no split)")
        .more().range(0, 1000).units("views");
    b.add(member(&O::patch_match, &PM::seed), "seed", "Random seed", "random seed (same seed, same cloud)").more().range(0, 1000000);
    b.add(&O::roi, "roi", "Keep only the photographed object",
          "auto: keep the dense points inside a box around what the cameras converge on, standing on its floor (written to "
          "dense/roi.json); off: keep everything; or a JSON file with a box {\"centre\": [x, y, z], \"size\": [sx, sy, sz], "
          "\"axes\": [[...], [...], [...]]}")
        .more().addedLater();
    b.add(&O::cut_background, "cut_background", "Cut the object from a plain background",
          "with a region of interest, also leave out what looks like the background around the object in each photo "
          "(OpenCV's grabCut, seeded by the box's outline): for a turntable or a plain backdrop; the cuts are in dense/masks")
        .more().addedLater();
    b.then([](O& o) {
      if (o.pmvs.window % 2 == 0) throw Error("dense.pmvs_window", "must be odd (3, 5, 7, 9 or 11)");
      if (o.max_cluster_views > 0 && o.max_cluster_views < o.fusion.min_views)
        throw Error("dense.max_cluster_views", "must be 0 or at least dense.min_views (" + std::to_string(o.fusion.min_views) + ")");
      o.patch_match.sigma_spatial = static_cast<float>(o.patch_match.window_radius);  // the window's size sets the weights' spread
      o.check();
    });
    return b;
  }();
  return s;
}

// dense.roi as the options take it: "off", or a box file. "auto" estimates the box from the sparse
// model and writes it to dense/roi.json (none where the cameras do not converge on an object);
// `described` says what was used, for the summary and the log.
std::string regionFile(const Project& project, const Reconstruction& sparse, const std::string& roi, nlohmann::json* described) {
  const fs::path written = project.denseDir() / "roi.json";
  if (roi == "off") {
    fs::remove(written);
    *described = {{"used", false}, {"why", "dense.roi is off"}};
    return "off";
  }
  if (roi != "auto") {
    if (!fs::exists(roi)) throw Error("dense.roi '" + roi + "'", "is neither auto, off nor a file that exists");
    const OrientedBox box = OrientedBox::fromJson(readJsonFile(roi, "region of interest"), roi);
    *described = {{"used", true}, {"why", "the box in " + roi}, {"box", box.toJson()}};
    return fs::absolute(roi).string();
  }
  const RegionEstimate e = estimateRegionOfInterest(sparse);
  if (!e.found) {
    logInfo("dense: no region of interest: ", e.why, "; every point is kept");
    fs::remove(written);
    *described = {{"used", false}, {"why", e.why}};
    return "off";
  }
  nlohmann::json box = e.box.toJson();
  box["why"] = e.why;
  box["sparse_points_inside"] = e.points_inside;
  fs::create_directories(project.denseDir());
  writeTextAtomic(written, box.dump(2) + "\n");
  logInfo("dense: region of interest ", e.box.size.x(), " x ", e.box.size.y(), " x ", e.box.size.z(), " ", e.why, " (", e.points_inside, " of ",
          sparse.points.size(), " sparse points inside; ", written.string(), ")");
  *described = {{"used", true}, {"why", e.why}, {"box", e.box.toJson()}, {"file", written.string()}};
  return written.string();
}

class DenseStage : public Stage {
 public:
  const StageSchema& schema() const override { return bound().schema(); }

  bool appliesTo(const Project& project) const override { return !project.isStereo(); }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.denseDir() / "fused.ply"};
  }

  // Task i of a plan: "dense.photometric" or "dense.geometric", the depth maps of a block of
  // views; "dense.fusion", the one task that fuses them all; "dense.pmvs", one view cluster's
  // patches. From the dense workspace's files only.
  void runTask(const Project& project, const TaskPlan& plan, size_t index, const Progress& progress) const override {
    const nlohmann::json& params = plan.data.at("params");
    const DenseOptions o = bound().read(params);
    const DepthMapContext context = loadDepthMapContext(project.denseDir());
    const nlohmann::json& work = plan.data.at("work");
    const size_t per = plan.data.at("per_task").get<size_t>(), items = plan.data.at("items").get<size_t>();
    if (work.at("phase") == "fusion") {
      runFusionTask(context, work, fusedCloudOptionsOf(o), progress);
    } else if (work.at("phase") == "pmvs") {
      const PmvsOptions po = pmvsOptionsOf(o);
      runBlock(per, items, index, [&](size_t k) { return pmvsClusterDone(project.denseDir(), work, k); },
               [&](size_t k, const Progress& p) { runPmvsClusterTask(context, work, k, po, p); }, progress);
    } else {
      runBlock(per, items, index, [&](size_t v) { return depthMapTaskDone(project.denseDir(), work, v); },
               [&](size_t v, const Progress& p) { runDepthMapTask(context, work, v, o.patch_match, o.geometric_iterations, p); }, progress);
    }
  }

  nlohmann::json run(Project& project, const nlohmann::json& given, const Progress& progress) const override {
    DenseOptions o = bound().read(given);
    if (!std::filesystem::exists(project.sparseDir() / "images.txt"))
      throw Error(project.sparseDir().string(), "no sparse model (run sfm first, or import known cameras)");
    const Reconstruction sparse = readColmapText(project.sparseDir());
    nlohmann::json region;
    o.roi = regionFile(project, sparse, o.roi, &region);
    for (const ProjectImage& im : project.images)
      if (!im.mask.empty()) o.photo_masks[im.name] = im.mask;
    nlohmann::json params = given;  // the tasks read the box from its file, wherever they run
    params["roi"] = o.roi;
    // The depth maps (PMVS clusters) as tasks on the project's executor: this computer, or a
    // cluster's job arrays (the photometric phase, the geometric one queued to start when it is
    // done, and the fusion, a whole-node job queued behind that).
    o.run_tasks = [&](const std::vector<DensePhase>& phases, const Progress& p) {
      std::vector<ChainedPlan> chain;
      const auto executor = makeExecutor(project);  // Slurm's asks sinfo for the partition's size
      for (const DensePhase& phase : phases) {
        ChainedPlan c;
        TaskPlan& plan = c.plan;
        plan.stage = "dense." + phase.plan.at("phase").get<std::string>();
        const size_t items = phase.items;
        const size_t per = phase.per_task > 0 ? phase.per_task : executor->itemsPerTask(items, "views");
        plan.count = (items + per - 1) / per;
        plan.data = {{"params", params}, {"per_task", per}, {"items", items}, {"work", phase.plan}};
        plan.one_at_a_time = true;  // each uses every core itself
        plan.whole_node = phase.whole_node;  // the fusion: on a cluster, a node of its own
        // A block whose items an earlier run left (recorded in the workspace) is not a task again;
        // a block recorded by an earlier run whose maps are no longer all there (deleted, or
        // rewritten part way by a run killed since) is one again: the executor's record alone
        // would only see its last map.
        for (size_t i = 0; i < plan.count; ++i) {
          const auto [first, last] = taskItems(per, items, i);
          bool all = true;
          for (size_t k = first; k < last && all; ++k) all = phase.done(k);
          if (all && !taskRecorded(project, plan, i)) {
            fs::create_directories(taskDir(project, plan.stage));
            markTaskFinished(project, plan, i);
          } else if (!all && taskRecorded(project, plan, i)) {
            forgetTaskFinished(project, plan, i);
          }
        }
        // Here the block's items one after another (the same function as a job's); the block's
        // last item is written last.
        c.local = [&phase, per, items](size_t i, const Progress& tp) { runBlock(per, items, i, phase.done, phase.local, tp); };
        c.output = [&phase, per, items](size_t i) { return phase.output(taskItems(per, items, i).second - 1); };
        c.weight = phase.weight;
        chain.push_back(std::move(c));
      }
      runTaskChain(project, chain, p);
      clearTasks(project, "dense");
    };
    const DenseReport r = reconstructDense(sparse, project.imageDir(), project.denseDir(), o, progress);
    if (o.method == DenseMethod::Pmvs)
      logInfo("dense: ", r.points, " PMVS patches from ", r.depth_maps, " views (", r.reused, " view clusters reused), peak memory ",
              static_cast<int>(r.peak_memory_mb), " MB");
    else
      logInfo("dense: ", r.points, " points from ", r.depth_maps, " depth maps (", r.reused, " reused), peak memory ",
              static_cast<int>(r.peak_memory_mb), " MB");
    nlohmann::json summary = r.toJson();
    summary["roi"] = region;
    return summary;
  }

 private:
  // The items of task i (each task `per` of `items`) not yet done, one after another, each its
  // share of the progress.
  static void runBlock(size_t per, size_t items, size_t i, const std::function<bool(size_t)>& done,
                       const std::function<void(size_t, const Progress&)>& compute, const Progress& progress) {
    const auto [first, last] = taskItems(per, items, i);
    for (size_t k = first; k < last; ++k)
      if (!done(k))
        compute(k, progress.sub(static_cast<double>(k - first) / (last - first), static_cast<double>(k + 1 - first) / (last - first)));
  }
};

}  // namespace

std::unique_ptr<Stage> makeDenseStage() { return std::make_unique<DenseStage>(); }

}  // namespace parallax
