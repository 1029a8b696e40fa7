// export: the textured model (texture/model.ply and its pages) in the formats asked for, under
// export/: model.ply (vertex colours), model.obj + model.mtl + PNGs, model.glb (textures inside),
// model.stl, model.fbx. Optionally recentred (the offset saved in export/offset.json).
#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "eval/cloud_eval.h"
#include "io/mesh_export.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "io/ply_mesh.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

class ExportStage : public Stage {
 public:
  const StageSchema& schema() const override {
    static const StageSchema s{
        "export",
        "Export",
        {
            {"ply", "PLY (MeshLab, CloudCompare)", ParamLevel::Basic, ParamType::Bool, true, {}, {}, "", "PLY with vertex colours (MeshLab, CloudCompare, Blender)"},
            {"obj", "OBJ with textures (MeshLab, Blender)", ParamLevel::Basic, ParamType::Bool, true, {}, {}, "", "OBJ + MTL + PNG textures (MeshLab, Blender, most 3D programs)"},
            {"glb", "GLB, glTF binary (Blender, web)", ParamLevel::Basic, ParamType::Bool, true, {}, {}, "", "glTF binary with the textures inside (Blender, web viewers)"},
            {"stl", "STL shape only (3D printing)", ParamLevel::Basic, ParamType::Bool, false, {}, {}, "", "STL, shape only (3D printing)"},
            {"fbx", "FBX (game engines)", ParamLevel::Basic, ParamType::Bool, false, {}, {}, "", "FBX (game engines)"},
            {"clouds", "Clouds Blender shows in colour", ParamLevel::More, ParamType::Bool, true, {}, {}, "", "also write the sparse and dense clouds as tiny coloured triangles, which Blender shows in colour"},
            {"recentre", "Move the model to the origin", ParamLevel::More, ParamType::Bool, false, {}, {}, "", "move the model's centre to the origin (large scenes; the offset is saved in offset.json)"},
        }};
    return s;
  }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.exportDir() / "summary.json"};
  }
  std::vector<std::filesystem::path> outputFolders(const Project& project) const override { return {project.exportDir()}; }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    const auto in = project.textureDir() / "model.ply";
    if (!std::filesystem::exists(in)) throw Error(in.string(), "no textured model (run texture first)");
    const TriangleMesh mesh = readMeshPly(in);
    std::vector<std::filesystem::path> pages;
    for (const auto& p : mesh.pages) pages.push_back(project.textureDir() / p);
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    if (params.at("recentre").get<bool>()) {
      for (const auto& v : mesh.vertices) offset += v.cast<double>();
      offset /= double(std::max<size_t>(1, mesh.vertices.size()));
    }
    const auto staged = project.dir() / ".export.staged";
    std::filesystem::remove_all(staged);
    std::filesystem::create_directories(staged);
    nlohmann::json files = nlohmann::json::array();
    const auto& formats = meshExportFormats();
    for (size_t i = 0; i < formats.size(); ++i) {
      progress.check();
      if (!params.at(formats[i]).get<bool>()) continue;
      progress.report(double(i) / formats.size(), "writing " + formats[i]);
      const ExportedFile f = exportMesh(mesh, pages, formats[i], staged / ("model." + formats[i]), offset);
      files.push_back({{"format", f.format}, {"file", f.path.filename().string()}, {"vertices", f.vertices}, {"faces", f.faces}});
    }
    if (params.at("clouds").get<bool>()) {
      // Blender 3.4 drops the colours of point-only PLY files; as small triangles they stay.
      const auto write_cloud = [&](const PointCloud& cloud, const std::string& name) {
        if (cloud.size() == 0) return;
        const double spacing = medianSpacing(cloud);
        TriangleMesh splats = cloudAsTriangles(cloud, std::max(1e-9, 0.8 * spacing), 2000000);
        for (auto& v : splats.vertices) v = (v.cast<double>() - offset).cast<float>();
        writeMeshPly(splats, staged / name);
        files.push_back({{"format", "ply"}, {"file", name}, {"vertices", splats.vertices.size()}, {"faces", splats.faces.size()},
                         {"points", splats.faces.size()}});
      };
      if (std::filesystem::exists(project.denseDir() / "fused.ply"))
        write_cloud(readCloudPly(project.denseDir() / "fused.ply"), "dense_cloud_blender.ply");
      if (std::filesystem::exists(project.sparseDir() / "points3D.txt")) {
        const Reconstruction sparse = readColmapText(project.sparseDir());
        PointCloud c;
        for (const auto& [id, p] : sparse.points) c.xyz.push_back(p.xyz.cast<float>()), c.rgb.push_back(p.color);
        write_cloud(c, "sparse_cloud_blender.ply");
      }
    }
    if (params.at("obj").get<bool>() || params.at("fbx").get<bool>())
      for (size_t p = 0; p < pages.size(); ++p) std::filesystem::copy_file(pages[p], staged / mesh.pages[p]);
    const nlohmann::json summary{{"files", files},
                                 {"offset", {offset.x(), offset.y(), offset.z()}},
                                 {"units", "scene units of the reconstruction (metres when the cameras were given in metres)"},
                                 {"axes", "as the reconstruction: no axis is swapped"}};
    if (params.at("recentre").get<bool>())
      writeTextAtomic(staged / "offset.json", nlohmann::json{{"offset", summary["offset"]}, {"meaning", "original = exported + offset"}}.dump(2) + "\n");
    writeTextAtomic(staged / "summary.json", summary.dump(2) + "\n");
    swapInDirectory(staged, project.exportDir());
    logInfo("export: ", files.size(), " file(s) in ", project.exportDir().string());
    return summary;
  }
};

}  // namespace

std::unique_ptr<Stage> makeExportStage() { return std::make_unique<ExportStage>(); }

}  // namespace parallax
