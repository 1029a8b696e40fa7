// texture: colours the hole-filled mesh (mesh/mesh_filled.ply) from the undistorted photos of the
// dense workspace (dense/images, dense/sparse): texture/model.ply (MeshLab's texture layout, vertex
// colours too) and texture/texture_N.png. The folder is written beside and swapped in whole.
#include <opencv2/imgcodecs.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "io/model_io.h"
#include "io/ply_mesh.h"
#include "pipeline/stage.h"
#include "texture/texturing.h"

namespace parallax {

namespace {

class TextureStage : public Stage {
 public:
  const StageSchema& schema() const override {
    static const StageSchema s{
        "texture",
        "Texture",
        {
            {"smoothness", "Fewer seams versus sharper photos", ParamLevel::Basic, ParamType::Float, 1.0, 0.0, 100.0, "", "how hard to avoid seams between photos, against taking the sharpest photo for every face"},
            {"smoothing_rounds", "Seam smoothing rounds", ParamLevel::More, ParamType::Int, 8, 0, 100, "rounds", "rounds of trading sharpness for fewer seams"},
            {"max_page_size", "Largest texture image", ParamLevel::Basic, ParamType::Int, 4096, 256, 16384, "px", "texture images are at most this many pixels square (more pages when needed)", {}, 2048, 8192},
            {"padding", "Padding around patches", ParamLevel::More, ParamType::Int, 2, 0, 16, "px", "photo pixels kept around each patch, so filtering does not bleed"},
            {"level_seams", "Even out colours at seams", ParamLevel::Basic, ParamType::Bool, true, {}, {}, "", "even out brightness and colour where two photos meet"},
        }};
    return s;
  }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.textureDir() / "model.ply"};
  }
  std::vector<std::filesystem::path> outputFolders(const Project& project) const override { return {project.textureDir()}; }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    const auto in = project.meshDir() / "mesh_filled.ply";
    if (!std::filesystem::exists(in)) throw Error(in.string(), "no mesh (run mesh and holes first)");
    const auto model = project.denseDir() / "sparse";
    if (!std::filesystem::exists(model / "images.txt"))
      throw Error(model.string(), "no undistorted cameras (run dense first): texturing needs registered photos");
    TriangleMesh mesh = readMeshPly(in);
    const Reconstruction rec = readColmapText(model);
    std::vector<TextureInput> views;
    for (const auto& v : denseViewsOf(rec)) {
      const auto path = project.denseDir() / "images" / v.name;
      cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
      if (image.empty()) throw Error(path.string(), "cannot read this undistorted photo");
      if (image.cols != v.width || image.rows != v.height)
        throw Error(path.string(), "its size does not match the camera in " + model.string());
      views.push_back({v, image});
      progress.check();
    }
    if (views.empty()) throw Error(model.string(), "no registered cameras: nothing to take colours from");
    TextureOptions o;
    o.smoothness = params.at("smoothness").get<double>();
    o.smoothing_rounds = params.at("smoothing_rounds").get<int>();
    o.page_size = params.at("max_page_size").get<int>();
    o.padding = params.at("padding").get<int>();
    o.level_seams = params.at("level_seams").get<bool>();
    TextureReport report;
    const std::vector<cv::Mat> pages = textureMesh(mesh, views, o, progress.sub(0.0, 0.95), report);
    // Everything goes into a folder beside texture/, swapped in whole when complete.
    const auto staged = project.dir() / ".texture.staged";
    std::filesystem::remove_all(staged);
    std::filesystem::create_directories(staged);
    for (size_t p = 0; p < pages.size(); ++p)
      if (!cv::imwrite((staged / mesh.pages[p]).string(), pages[p]))
        throw Error((staged / mesh.pages[p]).string(), "cannot write the texture page");
    writeMeshPly(mesh, staged / "model.ply");
    swapInDirectory(staged, project.textureDir());
    logInfo("texture: ", report.charts, " charts on ", report.pages, " page(s) of ", report.page_width, " px, ",
            report.unseen_faces, " faces no photo sees");
    return report.toJson();
  }
};

}  // namespace

std::unique_ptr<Stage> makeTextureStage() { return std::make_unique<TextureStage>(); }

}  // namespace parallax
