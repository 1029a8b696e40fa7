// mesh: screened Poisson surface from the dense cloud (dense/fused.ply), trimmed where no input point
// is near, then cleaned (manifold repair, small pieces dropped, optional decimation and smoothing).
// Writes mesh/mesh.ply atomically; on a cluster the solver runs as a whole-node job.
#include <filesystem>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "io/ply_mesh.h"
#include "mesh/mesh_cleanup.h"
#include "mesh/poisson.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

class MeshStage : public Stage {
 public:
  const StageSchema& schema() const override {
    static const StageSchema s{
        "mesh",
        "Mesh",
        {
            {"depth", "Surface detail", ParamLevel::Basic, ParamType::Int, 10, 5, 13, "levels", "detail of the surface: each level halves the smallest cell (10: about 1/1000 of the scene)", {}, 9, 11},
            {"scale", "Room around the cloud", ParamLevel::More, ParamType::Float, 1.1, 1.0, 2.0, "", "room around the cloud for the solver (box = cloud box times this)"},
            {"linear_fit", "Smoother vertex placement", ParamLevel::More, ParamType::Bool, false, {}, {}, "", "place surface vertices by linear interpolation (smoother on clean clouds)"},
            {"trim_density", "Trim weakly supported surface", ParamLevel::More, ParamType::Float, 0.02, 0.0, 0.5, "share", "drop the least supported share of the surface (where few points were)"},
            {"trim_distance", "Trim surface far from the points", ParamLevel::Basic, ParamType::Float, 2.0, 0.0, 100.0, "cells", "drop surface farther than this from every point (no bubbles where no camera saw; 0: off)"},
            {"min_component_share", "Drop loose pieces smaller than", ParamLevel::Basic, ParamType::Float, 0.01, 0.0, 1.0, "share", "drop loose pieces smaller than this share of the largest piece"},
            {"target_faces", "Most triangles", ParamLevel::Basic, ParamType::Int, 0, 0, 100000000, "faces", "simplify to at most this many triangles (0: keep all)"},
            {"smooth_iterations", "Smoothing rounds", ParamLevel::Basic, ParamType::Int, 0, 0, 50, "rounds", "light smoothing that does not shrink the surface (0: none)"},
        }};
    return s;
  }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.meshDir() / "mesh.ply"};
  }

  // The Poisson solver and the cleanup as one task (pipeline/executor.h): here in this thread, on a
  // cluster a job on a whole node (the solver's memory grows eightfold with each depth level). It
  // writes tasks/mesh/task_0.out/{mesh.ply, summary.json}; mesh.ply is then renamed into mesh/.
  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    // What the task reads: the dense cloud and the cameras (from whichever stages made them).
    const nlohmann::json data = {
        {"params", params}, {"inputs", {stageStamp(project, "sfm"), stageStamp(project, "dense"), stageStamp(project, "stereo-rig")}}};
    const std::filesystem::path out = runWholeNodeTask(
        project, "mesh", data, [&](const std::filesystem::path& dir, const Progress& p) { meshProject(project, params, dir, p); },
        progress.sub(0.0, 0.99), "mesh.ply");
    const nlohmann::json summary = readJsonFile(out / "summary.json", "the mesh task's summary");
    ensureWritableDir(project.meshDir());
    std::filesystem::rename(out / "mesh.ply", project.meshDir() / "mesh.ply");
    clearTasks(project, "mesh");
    return summary;
  }

  void runTask(const Project& project, const TaskPlan& plan, size_t, const Progress& progress) const override {
    runWholeNodeTaskHere(
        project, "mesh", [&](const std::filesystem::path& dir, const Progress& p) { meshProject(project, plan.data.at("params"), dir, p); },
        progress);
  }

  // The project's dense cloud meshed into dir/mesh.ply, its summary in dir/summary.json.
  static void meshProject(const Project& project, const nlohmann::json& params, const std::filesystem::path& dir, const Progress& progress) {
    const auto cloud_path = project.denseDir() / "fused.ply";
    if (!std::filesystem::exists(cloud_path)) throw Error(cloud_path.string(), "no dense cloud (run dense first)");
    PointCloud cloud = readCloudPly(cloud_path);
    if (cloud.size() == 0) throw Error(cloud_path.string(), "the dense cloud is empty: nothing to mesh");
    std::vector<Eigen::Vector3d> centres, axes;
    if (std::filesystem::exists(project.sparseDir() / "images.txt")) {
      const Reconstruction sparse = readColmapText(project.sparseDir());
      for (const auto& [id, img] : sparse.images)
        if (img.registered) centres.push_back(img.center()), axes.push_back(img.R().row(2).transpose());
    }
    const nlohmann::json summary = meshCloud(cloud, centres, axes, params, dir / "mesh.ply", progress);
    writeTextAtomic(dir / "summary.json", summary.dump(1) + "\n");
  }

  static nlohmann::json meshCloud(PointCloud& cloud, const std::vector<Eigen::Vector3d>& centres,
                                  const std::vector<Eigen::Vector3d>& axes, const nlohmann::json& params,
                                  const std::filesystem::path& out, const Progress& progress) {
    PoissonOptions po;
    po.depth = params.at("depth").get<int>();
    po.scale = params.at("scale").get<double>();
    po.linear_fit = params.at("linear_fit").get<bool>();
    po.trim_density = params.at("trim_density").get<double>();
    po.trim_distance = params.at("trim_distance").get<double>();
    PoissonReport pr;
    ensureNormals(cloud, centres, axes, po.normal_neighbours, pr);
    TriangleMesh mesh = poissonReconstruct(cloud, po, progress.sub(0.0, 0.8), pr);
    CleanupOptions co;
    co.min_component_share = params.at("min_component_share").get<double>();
    co.target_faces = params.at("target_faces").get<size_t>();
    co.smooth_iterations = params.at("smooth_iterations").get<int>();
    CleanupReport cr;
    cleanMesh(mesh, co, progress.sub(0.8, 0.97), cr);
    if (mesh.faces.empty()) throw Error("mesh", "nothing is left after trimming (lower mesh.trim_distance or mesh.trim_density)");
    const MeshTopology t = analyseTopology(mesh);
    ensureWritableDir(out.parent_path());
    writeMeshPly(mesh, out);
    logInfo("mesh: ", t.vertices, " vertices, ", t.faces, " faces, ", t.components, " components, ", t.boundary_loops,
            " holes");
    return {{"points", cloud.size()},
            {"vertices", t.vertices},
            {"faces", t.faces},
            {"components", t.components},
            {"holes", t.boundary_loops},
            {"watertight", t.watertight()},
            {"normals", pr.normals_oriented_by},
            {"cell_size", pr.cell_size},
            {"trimmed_faces", pr.trimmed_faces},
            {"removed_small_components", cr.small_components},
            {"repaired", cr.degenerate_faces + cr.duplicate_faces + cr.non_manifold_edge_faces + cr.split_vertices}};
  }
};

}  // namespace

std::unique_ptr<Stage> makeMeshStage() { return std::make_unique<MeshStage>(); }

nlohmann::json meshCloudFile(const std::filesystem::path& cloud_path, const nlohmann::json& params,
                             const std::filesystem::path& out, const Progress& progress) {
  PointCloud cloud = readCloudPly(cloud_path);
  if (cloud.size() == 0) throw Error(cloud_path.string(), "the cloud is empty: nothing to mesh");
  if (!cloud.hasNormals()) logInfo("mesh: ", cloud_path.string(), " has no normals; estimating them (no cameras: tangent-plane MST)");
  return MeshStage::meshCloud(cloud, {}, {}, params, out, progress);
}

}  // namespace parallax
