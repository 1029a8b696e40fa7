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
#include "pipeline/executor.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

namespace fs = std::filesystem;

class DenseStage : public Stage {
 public:
  const StageSchema& schema() const override {
    static const StageSchema s{
        "dense",
        "Dense cloud",
        {
            {"method", "Dense method", ParamLevel::Basic, ParamType::Choice, "patchmatch", 0, 0, "",
             "patchmatch: a depth map per photo, fused (denser, the default); pmvs: patches grown from matched features (PMVS)",
             {"patchmatch", "pmvs"}, nullptr, nullptr, {"Depth maps (PatchMatch, densest)", "Grown patches (PMVS, quicker)"}},
            {"max_image_size", "Largest photo size for dense points", ParamLevel::Basic, ParamType::Int, 1600, 200, 8000, "px", "photos are scaled so their long side is at most this for dense matching (larger: more points, slower)", {}, 1000, 2400},
            {"max_sources", "Photos compared with each photo", ParamLevel::Basic, ParamType::Int, 5, 1, 16, "views", "other photos each depth map is matched against"},
            {"iterations", "Refinement rounds", ParamLevel::Basic, ParamType::Int, 3, 1, 12, "", "PatchMatch propagation and refinement rounds", {}, 2, 4},
            {"geometric_iterations", "Rounds checking neighbouring depth maps", ParamLevel::More, ParamType::Int, 1, 0, 5, "", "rounds that also ask the neighbouring depth maps to agree (0: photometric only)", {}, 1, 2},
            {"window_radius", "Matching window half size", ParamLevel::More, ParamType::Int, 5, 1, 5, "px", "half size of the matching window"},
            {"window_step", "Matching window sampling step", ParamLevel::More, ParamType::Int, 2, 1, 5, "px", "sample every this many pixels of the window (2: four times faster than 1)"},
            {"max_cost", "Largest matching cost kept", ParamLevel::More, ParamType::Float, 0.5, 0.05, 1.5, "", "depths whose matching cost (1 - correlation) stays above this are dropped"},
            {"min_views", "Photos that must agree on a point", ParamLevel::Basic, ParamType::Int, 3, 2, 20, "views", "a point is kept when at least this many depth maps agree on it"},
            {"max_depth_error", "Largest depth disagreement", ParamLevel::More, ParamType::Float, 0.01, 0.0005, 0.2, "", "depths agree when they differ by less than this share"},
            {"max_normal_deg", "Largest normal disagreement", ParamLevel::More, ParamType::Float, 10.0, 1.0, 90.0, "deg", "normals agree when they differ by less than this angle"},
            {"max_reproj_px", "Largest reprojection disagreement", ParamLevel::More, ParamType::Float, 2.0, 0.25, 10.0, "px", "a point agrees when it reprojects within this distance"},
            {"outlier_std", "Drop stray points", ParamLevel::More, ParamType::Float, 0.0, 0.0, 10.0, "std", "drop points far from their neighbours (by this many standard deviations; 0: off)"},
            {"voxel_size", "Thin the cloud to one point per cube", ParamLevel::More, ParamType::Float, 0.0, 0.0, 1e9, "scene units", "keep one point per cube of this size (0: off)"},
            {"pmvs_cell_size", "Patch spacing (PMVS)", ParamLevel::More, ParamType::Int, 2, 1, 8, "px", "PMVS: one patch per cell of this many pixels in each photo (smaller: denser, slower)"},
            {"pmvs_window", "Patch size (PMVS)", ParamLevel::More, ParamType::Int, 7, 3, 11, "px", "PMVS: side of the square compared between photos (odd)"},
            {"pmvs_min_correlation", "Least patch match (PMVS)", ParamLevel::More, ParamType::Float, 0.7, 0.1, 0.99, "",
             "PMVS: a photo counts as seeing a patch when their correlation is at least this"},
            {"pmvs_rounds", "Grow and filter rounds (PMVS)", ParamLevel::More, ParamType::Int, 3, 1, 8, "", "PMVS: rounds of growing patches into empty cells, then filtering"},
            {"pmvs_seed_order", "Seed candidates tried by (PMVS)", ParamLevel::More, ParamType::Choice, "depth", 0, 0, "",
             "PMVS: depth: along the photo's viewing axis (PMVS); distance: straight-line distance from the camera (the garden paper)",
             {"depth", "distance"}, nullptr, nullptr, {"Depth along the view", "Distance from the camera"}},
            {"pmvs_sparse_seeds", "Seed from sparse points too (PMVS)", ParamLevel::More, ParamType::Bool, false, {}, {}, "",
             "PMVS: also start patches at the sparse model's points, where few corners are found (weak texture)"},
            {"pmvs_normal_correction", "Correct patch normals (PMVS)", ParamLevel::More, ParamType::Bool, true, {}, {}, "",
             "PMVS: tilt each patch to the plane through its neighbours when it matches as well (the garden paper)"},
            {"max_cluster_views", "Photos per cluster (PMVS)", ParamLevel::More, ParamType::Int, 0, 0, 1000, "views",
             "PMVS: split large photo sets into clusters of at most this many photos, densified one by one (0: no split)"},
            {"seed", "Random seed", ParamLevel::More, ParamType::Int, 1, 0, 1000000, "", "random seed (same seed, same cloud)"},
        }};
    return s;
  }

  bool appliesTo(const Project& project) const override { return !project.isStereo(); }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.denseDir() / "fused.ply"};
  }

  // Task i of a plan: "dense.photometric" or "dense.geometric", the depth maps of a block of
  // views; "dense.fusion", the one task that fuses them all; "dense.pmvs", one view cluster's
  // patches. From the dense workspace's files only.
  void runTask(const Project& project, const TaskPlan& plan, size_t index, const Progress& progress) const override {
    const nlohmann::json& params = plan.data.at("params");
    const DenseOptions o = options(params);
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

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    DenseOptions o = options(params);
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
    if (!std::filesystem::exists(project.sparseDir() / "images.txt"))
      throw Error(project.sparseDir().string(), "no sparse model (run sfm first, or import known cameras)");
    const Reconstruction sparse = readColmapText(project.sparseDir());
    const DenseReport r = reconstructDense(sparse, project.imageDir(), project.denseDir(), o, progress);
    if (o.method == DenseMethod::Pmvs)
      logInfo("dense: ", r.points, " PMVS patches from ", r.depth_maps, " views (", r.reused, " view clusters reused), peak memory ",
              static_cast<int>(r.peak_memory_mb), " MB");
    else
      logInfo("dense: ", r.points, " points from ", r.depth_maps, " depth maps (", r.reused, " reused), peak memory ",
              static_cast<int>(r.peak_memory_mb), " MB");
    return r.toJson();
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

  static DenseOptions options(const nlohmann::json& params) {
    DenseOptions o;
    o.method = params.at("method").get<std::string>() == "pmvs" ? DenseMethod::Pmvs : DenseMethod::PatchMatch;
    o.pmvs.cell_size = params.at("pmvs_cell_size").get<int>();
    o.pmvs.window = params.at("pmvs_window").get<int>();
    if (o.pmvs.window % 2 == 0) throw Error("dense.pmvs_window", "must be odd (3, 5, 7, 9 or 11)");
    o.pmvs.min_correlation = params.at("pmvs_min_correlation").get<float>();
    o.pmvs.rounds = params.at("pmvs_rounds").get<int>();
    o.pmvs.seed_order = params.at("pmvs_seed_order").get<std::string>() == "distance" ? SeedOrder::Distance : SeedOrder::Depth;
    o.pmvs.sparse_seeds = params.at("pmvs_sparse_seeds").get<bool>();
    o.pmvs.normal_correction = params.at("pmvs_normal_correction").get<bool>();
    o.max_cluster_views = params.at("max_cluster_views").get<int>();
    if (o.max_cluster_views > 0 && o.max_cluster_views < params.at("min_views").get<int>())
      throw Error("dense.max_cluster_views", "must be 0 or at least dense.min_views (" + std::to_string(params.at("min_views").get<int>()) + ")");
    o.max_image_size = params.at("max_image_size").get<int>();
    o.views.max_sources = params.at("max_sources").get<int>();
    o.patch_match.iterations = params.at("iterations").get<int>();
    o.geometric_iterations = params.at("geometric_iterations").get<int>();
    o.patch_match.window_radius = params.at("window_radius").get<int>();
    o.patch_match.window_step = params.at("window_step").get<int>();
    o.patch_match.sigma_spatial = static_cast<float>(o.patch_match.window_radius);
    o.patch_match.max_cost = params.at("max_cost").get<float>();
    o.patch_match.seed = params.at("seed").get<unsigned>();
    o.fusion.min_views = params.at("min_views").get<int>();
    o.fusion.max_depth_error = params.at("max_depth_error").get<double>();
    o.fusion.max_normal_deg = params.at("max_normal_deg").get<double>();
    o.fusion.max_reproj_px = params.at("max_reproj_px").get<double>();
    o.outlier_std = params.at("outlier_std").get<double>();
    o.voxel_size = params.at("voxel_size").get<double>();
    return o;
  }
};

}  // namespace

std::unique_ptr<Stage> makeDenseStage() { return std::make_unique<DenseStage>(); }

}  // namespace parallax
