// texture: colours the hole-filled mesh (mesh/mesh_filled.ply) from the undistorted photos of the
// dense workspace (dense/images, dense/sparse): texture/model.ply (MeshLab's texture layout, vertex
// colours too) and texture/texture_N.png. The folder is written beside and swapped in whole.
#include <fstream>
#include <map>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/timer.h"
#include "io/image_codec.h"
#include "io/model_io.h"
#include "io/ply_mesh.h"
#include "mvs/view_mask.h"
#include "pipeline/executor.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"
#include "tasks/task_record.h"
#include "texture/texturing.h"

namespace parallax {

namespace {

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
const BoundSchema<TextureOptions>& bound() {
  static const BoundSchema<TextureOptions> s = [] {
    using O = TextureOptions;
    BoundSchema<O> b("texture", "Texture");
    b.add(&O::smoothness, "smoothness", "Fewer seams versus sharper photos",
          "how hard to avoid seams between photos, against taking the sharpest photo for every face")
        .range(0.0, 100.0);
    b.add(&O::smoothing_rounds, "smoothing_rounds", "Seam smoothing rounds", "rounds of trading sharpness for fewer seams")
        .more().range(0, 100).units("rounds");
    b.add(&O::page_size, "max_page_size", "Largest texture image", "texture images are at most this many pixels square (more pages when needed)")
        .range(256, 16384).units("px").presets(2048, 8192);
    b.add(&O::padding, "padding", "Padding around patches", "photo pixels kept around each patch, so filtering does not bleed")
        .more().range(0, 16).units("px");
    b.add(&O::level_seams, "level_seams", "Even out colours at seams", "even out brightness and colour where two photos meet");
    b.then([](O& o) { o.check(); });
    return b;
  }();
  return s;
}

class TextureStage : public Stage {
 public:
  const StageSchema& schema() const override { return bound().schema(); }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.textureDir() / "model.ply"};
  }
  std::vector<std::filesystem::path> outputFolders(const Project& project) const override { return {project.textureDir()}; }

  // Three kinds of task. texture.visibility, task i: which faces each photo of its block sees, and
  // how well (the data term), from the mesh and the cameras alone. texture.layout, one task: the
  // photo per face, charts, pages and seams (tasks/texture.layout/task_0.out/). texture.pages,
  // task i: atlas page i, drawn from its layout (page_i.layout there) and the photos its charts use only.
  void runTask(const Project& project, const TaskPlan& plan, size_t index, const Progress& progress) const override {
    if (plan.stage == kPagesPlan) return drawPage(project, plan, index, progress);
    if (plan.stage == kLayoutPlan) {
      const TaskPlan visibility = readTaskPlan(project, kVisibilityPlan);
      if (hexHash(fnv1a(visibility.data.dump())) != plan.data.at("visibility").get<std::string>())
        throw Error(taskDir(project, kVisibilityPlan).string(), "holds another visibility plan than the layout was planned with (run texture again)");
      return runWholeNodeTaskHere(
          project, kLayoutPlan,
          [&](const std::filesystem::path& dir, const Progress& p) { layoutTask(project, plan.data.at("params"), visibility, dir, p); }, progress);
    }
    const TriangleMesh mesh = readMeshPly(project.meshDir() / "mesh_filled.ply");
    const std::vector<DenseView> views = denseViewsOf(readColmapText(project.denseDir() / "sparse"));
    writeSeen(project, plan, index, views, mesh, progress);
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    const auto in = project.meshDir() / "mesh_filled.ply";
    if (!std::filesystem::exists(in)) throw Error(in.string(), "no mesh (run mesh and holes first)");
    const auto model = project.denseDir() / "sparse";
    if (!std::filesystem::exists(model / "images.txt"))
      throw Error(model.string(), "no undistorted cameras (run dense first): texturing needs registered photos");
    TriangleMesh mesh = readMeshPly(in);
    const Reconstruction rec = readColmapText(model);
    const std::vector<DenseView> cameras = denseViewsOf(rec);
    if (cameras.empty()) throw Error(model.string(), "no registered cameras: nothing to take colours from");
    // 1. The data term as tasks of a block of photos each (pipeline/executor.h): the part that grows
    // with photos x faces.
    Timer timer;
    ChainedPlan visibility;
    TaskPlan& plan = visibility.plan;
    plan.stage = kVisibilityPlan;
    const size_t per = makeExecutor(project)->itemsPerTask(cameras.size(), "views");
    plan.count = (cameras.size() + per - 1) / per;
    plan.data = {{"per_task", per},
                 {"views", cameras.size()},
                 {"min_cos", TextureOptions().min_cos},
                 {"mesh", fileStamp(in)},
                 {"cameras", fileStamp(model / "images.txt") + "|" + fileStamp(model / "cameras.txt")},
                 {"holes", project.stage("holes").stamp},
                 {"dense", project.stage("dense").stamp}};
    visibility.local = [&](size_t i, const Progress& p) { writeSeen(project, plan, i, cameras, mesh, p); };
    visibility.output = [&](size_t i) { return taskOutput(project, kVisibilityPlan, i, ".bin"); };
    visibility.weight = 0.25;
    // 2. A photo per face, the charts, the atlas layout and the seam offsets: one task that needs
    // the whole mesh (on a cluster, a node of its own, queued behind the visibility array).
    ChainedPlan layout = wholeNodePlan(
        project, kLayoutPlan, {{"params", params}, {"visibility", hexHash(fnv1a(plan.data.dump()))}},
        [&](const std::filesystem::path& dir, const Progress& p) { layoutTask(project, params, plan, dir, p); }, "model.ply");
    layout.weight = 0.2;
    runTaskChain(project, {visibility, layout}, progress.sub(0.0, 0.45));
    const std::filesystem::path laid = taskOutput(project, kLayoutPlan, 0, ".out");
    const nlohmann::json laid_out = readJsonFile(laid / "layout.json", "the texture layout task's summary");
    const double layout_s = timer.seconds();
    // 3. Each page a task: it reads its layout and the photos on it, and writes the page's PNG.
    TaskPlan pages;
    pages.stage = kPagesPlan;
    pages.count = laid_out.at("layouts").size();
    pages.one_at_a_time = true;  // a page uses every core itself (and one page's photos at a time in memory)
    pages.data = {{"layouts", laid_out.at("layouts")}};
    const auto page_output = [&](size_t i) { return taskOutput(project, kPagesPlan, i, ".png"); };
    runTasks(project, pages, [&](size_t i, const Progress& p) { drawPage(project, pages, i, p); }, page_output, progress.sub(0.45, 0.95));
    const double pages_s = timer.seconds();
    // 4. The merge: the pages and the model into a folder beside texture/, swapped in whole.
    const std::vector<std::string> names = laid_out.at("page_names").get<std::vector<std::string>>();
    if (names.size() != pages.count) throw Error((laid / "layout.json").string(), "names a different number of pages than it lays out");
    const auto staged = project.dir() / ".texture.staged";
    std::filesystem::remove_all(staged);
    std::filesystem::create_directories(staged);
    for (size_t p = 0; p < pages.count; ++p) std::filesystem::rename(page_output(p), staged / names[p]);
    std::filesystem::rename(laid / "model.ply", staged / "model.ply");
    swapInDirectory(staged, project.textureDir());
    clearTasks(project, "texture");
    const nlohmann::json report = laid_out.at("report");
    logDebug("texture: visibility and layout ", layout_s, " s, pages ", pages_s - layout_s, " s, merge ", timer.seconds() - pages_s, " s");
    logInfo("texture: ", report.at("charts").get<size_t>(), " charts on ", report.at("pages").get<size_t>(), " page(s) of ",
            report.at("page_width").get<int>(), " px, ", report.at("unseen_faces").get<size_t>(), " faces no photo sees");
    return report;
  }

 private:
  static constexpr const char* kVisibilityPlan = "texture.visibility";
  static constexpr const char* kLayoutPlan = "texture.layout";
  static constexpr const char* kPagesPlan = "texture.pages";

  static std::filesystem::path layoutPath(const Project& project, size_t i) {
    return taskOutput(project, kLayoutPlan, 0, ".out") / ("page_" + std::to_string(i) + ".layout");
  }

  // The layout task: from the mesh, the cameras and the visibility tasks' outputs, into `dir`: each
  // page's layout (page_I.layout), the mesh with its texture coordinates and vertex colours
  // (model.ply) and layout.json (the report, the pages' names and the layouts' hashes).
  static void layoutTask(const Project& project, const nlohmann::json& params, const TaskPlan& visibility, const std::filesystem::path& dir,
                         const Progress& progress) {
    TriangleMesh mesh = readMeshPly(project.meshDir() / "mesh_filled.ply");
    const std::vector<DenseView> cameras = denseViewsOf(readColmapText(project.denseDir() / "sparse"));
    if (cameras.size() != visibility.data.at("views").get<size_t>())
      throw Error((project.denseDir() / "sparse").string(), "has other cameras than the texture's visibility plan");
    std::vector<FacesSeen> seen(cameras.size());
    for (size_t t = 0; t < visibility.count; ++t) readSeen(taskOutput(project, kVisibilityPlan, t, ".bin"), visibility, t, mesh, seen);
    TextureReport report;
    const std::vector<TexturePage> layout = layoutTexture(mesh, cameras, seen, bound().read(params), photoSource(project, &cameras), progress, report);
    seen.clear();
    nlohmann::json hashes = nlohmann::json::array();
    for (size_t i = 0; i < layout.size(); ++i) {
      const std::string bytes = serializeTexturePage(layout[i]);
      writeTextAtomic(dir / ("page_" + std::to_string(i) + ".layout"), bytes);
      hashes.push_back(hexHash(fnv1a(bytes)));
    }
    writeMeshPly(mesh, dir / "model.ply");
    writeTextAtomic(dir / "layout.json", nlohmann::json{{"report", report.toJson()}, {"page_names", mesh.pages}, {"layouts", hashes}}.dump(1) + "\n");
  }

  // The undistorted photos of the dense workspace, by name; with the cameras, each checked against
  // its camera's size.
  static PhotoSource photoSource(const Project& project, const std::vector<DenseView>* cameras) {
    std::map<std::string, std::pair<int, int>> sizes;
    if (cameras)
      for (const auto& v : *cameras) sizes[v.name] = {v.width, v.height};
    const auto dir = project.denseDir() / "images";
    const auto model = project.denseDir() / "sparse";
    return [dir, model, sizes](const std::string& name) {
      const auto path = dir / name;
      cv::Mat image = readImage(path, ImageMode::Colour);
      const auto it = sizes.find(name);
      if (it != sizes.end() && (image.cols != it->second.first || image.rows != it->second.second))
        throw Error(path.string(), "its size does not match the camera in " + model.string());
      return image;
    };
  }

  // Page task i: its layout (checked against the plan), drawn, written as tasks/texture.pages/task_i.png.
  static void drawPage(const Project& project, const TaskPlan& plan, size_t index, const Progress& progress) {
    const auto file = layoutPath(project, index);
    const auto& hashes = plan.data.at("layouts");
    if (index >= hashes.size()) throw Error(file.string(), "is not in the texture plan (run texture again)");
    const std::string bytes = readTextFile(file);
    if (hexHash(fnv1a(bytes)) != hashes.at(index).get<std::string>())
      throw Error(file.string(), "is not the layout this texture plan was made with (run texture again)");
    const TexturePage page = parseTexturePage(bytes, file.string());
    const cv::Mat image = drawTexturePage(page, photoSource(project, nullptr), progress);
    const std::vector<unsigned char> png = encodeImage(image, ".png");
    writeFileAtomic(taskOutput(project, kPagesPlan, index, ".png"),
                    [&](std::ostream& os) { os.write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size())); });
  }

  static std::pair<size_t, size_t> blockOf(const TaskPlan& plan, size_t i) {
    return taskItems(plan.data.at("per_task").get<size_t>(), plan.data.at("views").get<size_t>(), i);
  }

  // task_i.bin: for each photo of the block, its count of faces seen, then (face, area) pairs.
  static void writeSeen(const Project& project, const TaskPlan& plan, size_t index, const std::vector<DenseView>& views,
                        const TriangleMesh& mesh, const Progress& progress) {
    const auto [first, last] = blockOf(plan, index);
    if (last > views.size()) throw Error((project.denseDir() / "sparse").string(), "has fewer cameras than the texture plan");
    const double min_cos = plan.data.at("min_cos").get<double>();
    std::vector<FacesSeen> seen;
    for (size_t v = first; v < last; ++v) {
      progress.check();
      // The dense stage's mask of the view (the photo's own, the region's silhouette), if it made one.
      const cv::Mat mask = readViewMask(project.denseDir(), views[v].name);
      seen.push_back(facesSeenBy(mesh, views[v], min_cos, mask.empty() ? nullptr : &mask));
    }
    writeFileAtomic(taskOutput(project, kVisibilityPlan, index, ".bin"), [&](std::ostream& os) {
      for (const auto& s : seen) {
        const uint64_t n = s.size();
        os.write(reinterpret_cast<const char*>(&n), sizeof n);
        for (const auto& [f, area] : s) {
          const int32_t face = f;
          os.write(reinterpret_cast<const char*>(&face), sizeof face);
          os.write(reinterpret_cast<const char*>(&area), sizeof area);
        }
      }
    });
  }

  static void readSeen(const std::filesystem::path& path, const TaskPlan& plan, size_t index, const TriangleMesh& mesh,
                       std::vector<FacesSeen>& seen) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path.string(), "cannot read this texture task's output");
    const auto [first, last] = blockOf(plan, index);
    for (size_t v = first; v < last; ++v) {
      uint64_t n = 0;
      if (!in.read(reinterpret_cast<char*>(&n), sizeof n) || n > mesh.faces.size())
        throw Error(path.string(), "is cut short or damaged (run texture again)");
      seen[v].resize(n);
      for (auto& [f, area] : seen[v]) {
        int32_t face = 0;
        if (!in.read(reinterpret_cast<char*>(&face), sizeof face) || !in.read(reinterpret_cast<char*>(&area), sizeof area) || face < 0 ||
            static_cast<size_t>(face) >= mesh.faces.size())
          throw Error(path.string(), "is cut short or damaged (run texture again)");
        f = face;
      }
    }
  }
};

}  // namespace

std::unique_ptr<Stage> makeTextureStage() { return std::make_unique<TextureStage>(); }

}  // namespace parallax
