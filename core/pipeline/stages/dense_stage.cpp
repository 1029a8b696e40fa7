// dense: PatchMatch depth and normal maps for every registered view, geometric consistency, and
// fusion into dense/fused.ply, in COLMAP's workspace layout (see mvs/dense_reconstructor.h).
// Depth maps are per-view tasks kept across runs, so a cancelled or killed run resumes.
#include "base/error.h"
#include "base/log.h"
#include "io/model_io.h"
#include "mvs/dense_reconstructor.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

class DenseStage : public Stage {
 public:
  const StageSchema& schema() const override {
    static const StageSchema s{
        "dense",
        "Dense cloud",
        {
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
            {"seed", "Random seed", ParamLevel::More, ParamType::Int, 1, 0, 1000000, "", "random seed (same seed, same cloud)"},
        }};
    return s;
  }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.denseDir() / "fused.ply"};
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    DenseOptions o;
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
    if (!std::filesystem::exists(project.sparseDir() / "images.txt"))
      throw Error(project.sparseDir().string(), "no sparse model (run sfm first, or import known cameras)");
    const Reconstruction sparse = readColmapText(project.sparseDir());
    const DenseReport r = reconstructDense(sparse, project.imageDir(), project.denseDir(), o, progress);
    logInfo("dense: ", r.points, " points from ", r.depth_maps, " depth maps (", r.reused, " reused), peak memory ",
            static_cast<int>(r.peak_memory_mb), " MB");
    return r.toJson();
  }
};

}  // namespace

std::unique_ptr<Stage> makeDenseStage() { return std::make_unique<DenseStage>(); }

}  // namespace parallax
