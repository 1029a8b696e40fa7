// export: the textured model (texture/model.ply and its pages) in the formats asked for, under
// export/: model.ply (vertex colours), model.obj + model.mtl + PNGs, model.glb (textures inside),
// model.stl, model.fbx. Turned upright by default (geometry/upright.h: +Z up for PLY, OBJ and STL
// as MeshLab and Blender expect, +Y up for glTF and FBX as those formats define; the transform in
// export/orientation.json), and optionally recentred (the offset saved in export/offset.json).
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
#include "scene/model_upright.h"

namespace parallax {

namespace {

// The stage's parameters (pipeline/param_binding.h): a flag per format, then what goes with them.
enum class Orient { Auto, None };

struct ExportParams {
  bool ply = true, obj = true, glb = true, stl = false, fbx = false;
  bool clouds = true;
  bool recentre = false;
  Orient orient = Orient::Auto;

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
    b.addChoice(&P::orient, "orient", "Stand the model upright",
                "auto: turn the model so that up is up (from the photos' level rows, then the floor or table it stands on) "
                "with its floor at height 0; none: keep the frame structure from motion chose (the transform is in orientation.json)",
                {{"auto", Orient::Auto, "Upright, standing on its floor"}, {"none", Orient::None, "As reconstructed"}});
    return b;
  }();
  return s;
}

// exported = rotation * (reconstructed - origin); identity where the model is not turned.
struct ExportFrame {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  nlohmann::json summary;

  Eigen::Vector3f point(const Eigen::Vector3f& v) const { return (rotation * (v.cast<double>() - origin)).cast<float>(); }
};

// Up from the sparse model's cameras and points (the floor; the mesh's vertices where the cameras
// were given and there are no sparse points), logged and described.
ExportFrame uprightFrame(const Reconstruction& sparse, const TriangleMesh& mesh) {
  ExportFrame f;
  std::vector<Eigen::Vector3d> vertices;
  if (sparse.points.size() < kFewestSparsePoints)
    for (const auto& v : mesh.vertices) vertices.push_back(v.cast<double>());
  const UprightEstimate e = uprightOfModel(sparse, vertices);
  if (!e.found) {
    logWarn("export: no cameras to tell which way is up; the model keeps its reconstructed frame");
    f.summary = {{"method", "none"}, {"why", "fewer than two registered cameras"}};
    return f;
  }
  f.rotation = e.rotation;
  f.origin = e.origin;
  f.summary = {{"method", e.method}, {"up_in_reconstruction", {e.up.x(), e.up.y(), e.up.z()}}, {"floor", e.floor}};
  if (e.floor) f.summary["floor_points"] = e.floor_points, f.summary["floor_vs_cameras_deg"] = e.floor_angle_deg;
  logInfo("export: up from the ", e.method == "floor" ? "floor (the largest level plane below the model, " : "cameras' level image rows",
          e.floor ? std::to_string(e.floor_points) + " points, " + std::to_string(e.floor_angle_deg) + " degrees from the cameras' up)" : "");
  return f;
}

// The mesh in the export frame; yUp: (x, y, z) -> (x, z, -y), the axes glTF and FBX define.
TriangleMesh inFrame(const TriangleMesh& mesh, const ExportFrame& f, bool y_up) {
  TriangleMesh m = mesh;
  const auto swap = [y_up](const Eigen::Vector3f& v) { return y_up ? Eigen::Vector3f(v.x(), v.z(), -v.y()) : v; };
  const Eigen::Matrix3f r = f.rotation.cast<float>();
  for (auto& v : m.vertices) v = swap(f.point(v));
  for (auto& n : m.normals) n = swap(r * n);
  return m;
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
    const bool has_sparse = std::filesystem::exists(project.sparseDir() / "images.txt");
    const Reconstruction sparse = has_sparse ? readColmapText(project.sparseDir()) : Reconstruction{};
    const ExportFrame frame = e.orient == Orient::Auto ? uprightFrame(sparse, mesh) : ExportFrame{};
    const bool turned = e.orient == Orient::Auto && frame.summary.value("method", "none") != "none";
    const TriangleMesh z_up = inFrame(mesh, frame, false);
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    if (e.recentre) {
      for (const auto& v : z_up.vertices) offset += v.cast<double>();
      offset /= double(std::max<size_t>(1, z_up.vertices.size()));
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
      const bool y_up = turned && (formats[i] == "glb" || formats[i] == "fbx");
      const Eigen::Vector3d format_offset = y_up ? Eigen::Vector3d(offset.x(), offset.z(), -offset.y()) : offset;
      const ExportedFile f = exportMesh(y_up ? inFrame(mesh, frame, true) : z_up, pages, formats[i], staged / ("model." + formats[i]), format_offset);
      files.push_back({{"format", f.format}, {"file", f.path.filename().string()}, {"vertices", f.vertices}, {"faces", f.faces}});
    }
    if (e.clouds) {
      // Blender 3.4 drops the colours of point-only PLY files; as small triangles they stay.
      const auto write_cloud = [&](const PointCloud& cloud, const std::string& name) {
        if (cloud.size() == 0) return;
        const double spacing = medianSpacing(cloud);
        TriangleMesh splats = inFrame(cloudAsTriangles(cloud, std::max(1e-9, 0.8 * spacing), 2000000), frame, false);
        for (auto& v : splats.vertices) v = (v.cast<double>() - offset).cast<float>();
        writeMeshPly(splats, staged / name);
        files.push_back({{"format", "ply"}, {"file", name}, {"vertices", splats.vertices.size()}, {"faces", splats.faces.size()},
                         {"points", splats.faces.size()}});
      };
      if (std::filesystem::exists(project.denseDir() / "fused.ply"))
        write_cloud(readCloudPly(project.denseDir() / "fused.ply"), "dense_cloud_blender.ply");
      if (!sparse.points.empty()) {
        PointCloud c;
        for (const auto& [id, p] : sparse.points) c.xyz.push_back(p.xyz.cast<float>()), c.rgb.push_back(p.color);
        write_cloud(c, "sparse_cloud_blender.ply");
      }
    }
    if (e.obj || e.fbx)
      for (size_t p = 0; p < pages.size(); ++p) std::filesystem::copy_file(pages[p], staged / mesh.pages[p]);
    nlohmann::json summary{{"files", files},
                           {"offset", {offset.x(), offset.y(), offset.z()}},
                           {"units", "scene units of the reconstruction (metres when the cameras were given in metres)"},
                           {"axes", turned ? "upright: +Z up in PLY, OBJ and STL; +Y up in glTF and FBX (as those formats define)"
                                           : "as the reconstruction: no axis is swapped"}};
    if (e.orient == Orient::Auto) {
      nlohmann::json o = frame.summary;
      nlohmann::json r = nlohmann::json::array();
      for (int i = 0; i < 3; ++i) r.push_back({frame.rotation(i, 0), frame.rotation(i, 1), frame.rotation(i, 2)});
      o["rotation"] = r;
      o["origin"] = {frame.origin.x(), frame.origin.y(), frame.origin.z()};
      o["meaning"] = "PLY/OBJ/STL = rotation * (reconstruction - origin) - offset; the sparse and dense outputs keep the reconstruction's frame";
      summary["orientation"] = o;
      writeTextAtomic(staged / "orientation.json", o.dump(2) + "\n");
    }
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
