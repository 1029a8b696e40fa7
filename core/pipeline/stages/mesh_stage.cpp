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
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
struct MeshParams {
  PoissonOptions poisson;
  CleanupOptions cleanup;
};

const BoundSchema<MeshParams>& bound() {
  static const BoundSchema<MeshParams> s = [] {
    using P = MeshParams;
    using PO = PoissonOptions;
    using C = CleanupOptions;
    BoundSchema<P> b("mesh", "Mesh");
    b.add(member(&P::poisson, &PO::depth), "depth", "Surface detail",
          "detail of the surface: each level halves the smallest cell (10: about 1/1000 of the scene)")
        .range(5, 13).units("levels").presets(9, 11);
    b.add(member(&P::poisson, &PO::scale), "scale", "Room around the cloud", "room around the cloud for the solver (box = cloud box times this)")
        .more().range(1.0, 2.0);
    b.add(member(&P::poisson, &PO::linear_fit), "linear_fit", "Smoother vertex placement",
          "place surface vertices by linear interpolation (smoother on clean clouds)")
        .more();
    b.add(member(&P::poisson, &PO::trim_density), "trim_density", "Trim weakly supported surface",
          "drop the least supported share of the surface (where few points were)")
        .more().range(0.0, 0.5).units("share");
    b.add(member(&P::poisson, &PO::trim_distance), "trim_distance", "Trim surface far from the points",
          "drop surface farther than this from every point (no bubbles where no camera saw; 0: off)")
        .range(0.0, 100.0).units("cells");
    b.add(member(&P::cleanup, &C::min_component_share), "min_component_share", "Drop loose pieces smaller than",
          "drop loose pieces smaller than this share of the largest piece")
        .range(0.0, 1.0).units("share");
    b.add(member(&P::cleanup, &C::target_faces), "target_faces", "Most triangles", "simplify to at most this many triangles (0: keep all)")
        .range(0, 100000000).units("faces");
    b.add(member(&P::cleanup, &C::smooth_iterations), "smooth_iterations", "Smoothing rounds",
          "light smoothing that does not shrink the surface (0: none)")
        .range(0, 50).units("rounds");
    b.then([](P& p) { p.poisson.check(); });
    return b;
  }();
  return s;
}

class MeshStage : public Stage {
 public:
  const StageSchema& schema() const override { return bound().schema(); }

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
    const MeshParams p = bound().read(params);
    const PoissonOptions& po = p.poisson;
    PoissonReport pr;
    ensureNormals(cloud, centres, axes, po.normal_neighbours, pr);
    TriangleMesh mesh = poissonReconstruct(cloud, po, progress.sub(0.0, 0.8), pr);
    CleanupReport cr;
    cleanMesh(mesh, p.cleanup, progress.sub(0.8, 0.97), cr);
    if (mesh.faces.empty()) throw Error("mesh", "nothing is left after trimming (lower mesh.trim_distance or mesh.trim_density)");
    const MeshTopology t = analyseTopology(mesh);
    ensureWritableDir(out.parent_path());
    writeMeshPly(mesh, out);
    logInfo("mesh: ", t.vertices, " vertices, ", t.faces, " faces, ", t.components, " components, ", t.boundary_loops,
            " holes; ", cr.small_components, " loose pieces removed (", cr.small_component_faces, " faces)");
    return {{"points", cloud.size()},
            {"vertices", t.vertices},
            {"faces", t.faces},
            {"components", t.components},
            {"holes", t.boundary_loops},
            {"watertight", t.watertight()},
            {"normals", pr.normals_oriented_by},
            {"cell_size", pr.cell_size},     {"point_spacing", pr.point_spacing},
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
