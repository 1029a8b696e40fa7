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
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"

namespace parallax {

namespace {

// The stage's parameters (pipeline/param_binding.h): a flag per format, then what goes with them.
struct ExportParams {
  bool ply = true, obj = true, glb = true, stl = false, fbx = false;
  bool clouds = true;
  bool recentre = false;

  // Whether a format of meshExportFormats() was asked for.
  bool wants(const std::string& format) const {
    if (format == "ply") return ply;
    if (format == "obj") return obj;
    if (format == "glb") return glb;
    if (format == "stl") return stl;
    if (format == "fbx") return fbx;
    throw Error("export." + format, "is no format this stage knows");
  }
};

const BoundSchema<ExportParams>& bound() {
  static const BoundSchema<ExportParams> s = [] {
    using P = ExportParams;
    BoundSchema<P> b("export", "Export");
    b.add(&P::ply, "ply", "PLY (MeshLab, CloudCompare)", "PLY with vertex colours (MeshLab, CloudCompare, Blender)");
    b.add(&P::obj, "obj", "OBJ with textures (MeshLab, Blender)", "OBJ + MTL + PNG textures (MeshLab, Blender, most 3D programs)");
    b.add(&P::glb, "glb", "GLB, glTF binary (Blender, web)", "glTF binary with the textures inside (Blender, web viewers)");
    b.add(&P::stl, "stl", "STL shape only (3D printing)", "STL, shape only (3D printing)");
    b.add(&P::fbx, "fbx", "FBX (game engines)", "FBX (game engines)");
    b.add(&P::clouds, "clouds", "Clouds Blender shows in colour",
          "also write the sparse and dense clouds as tiny coloured triangles, which Blender shows in colour")
        .more();
    b.add(&P::recentre, "recentre", "Move the model to the origin",
          "move the model's centre to the origin (large scenes; the offset is saved in offset.json)")
        .more();
    return b;
  }();
  return s;
}

class ExportStage : public Stage {
 public:
  const StageSchema& schema() const override { return bound().schema(); }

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
    const ExportParams e = bound().read(params);
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    if (e.recentre) {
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
      if (!e.wants(formats[i])) continue;
      progress.report(double(i) / formats.size(), "writing " + formats[i]);
      const ExportedFile f = exportMesh(mesh, pages, formats[i], staged / ("model." + formats[i]), offset);
      files.push_back({{"format", f.format}, {"file", f.path.filename().string()}, {"vertices", f.vertices}, {"faces", f.faces}});
    }
    if (e.clouds) {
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
    if (e.obj || e.fbx)
      for (size_t p = 0; p < pages.size(); ++p) std::filesystem::copy_file(pages[p], staged / mesh.pages[p]);
    const nlohmann::json summary{{"files", files},
                                 {"offset", {offset.x(), offset.y(), offset.z()}},
                                 {"units", "scene units of the reconstruction (metres when the cameras were given in metres)"},
                                 {"axes", "as the reconstruction: no axis is swapped"}};
    if (e.recentre)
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
