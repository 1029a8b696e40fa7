// The surface stages on the built-in sample, whose true surface is known: the Poisson mesh against
// it, holes cut on purpose found and filled within a bound of it, the manual fill by id with undo,
// and bad input. Kills at random moments of these stages: crash_safety_test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>

#include "base/atomic_file.h"
#include "base/error.h"
#include "eval/synthetic_scene.h"
#include "io/ply_cloud.h"
#include "io/mesh_export.h"
#include "io/model_io.h"
#include "io/ply_mesh.h"
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include "texture/rasterizer.h"
#include "texture/texturing.h"
#include "mesh/holes.h"
#include "mesh/mesh_cleanup.h"
#include "mesh/poisson.h"
#include "pipeline/hole_edits.h"
#include "pipeline/known_cameras_project.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {

struct DistanceStats {
  double mean = 0, p95 = 0, max = 0;
};
DistanceStats toTrueSurface(const std::vector<Eigen::Vector3f>& points) {
  std::vector<double> d;
  d.reserve(points.size());
  for (const auto& p : points) d.push_back(sampleSurfaceDistance(p.cast<double>()));
  DistanceStats s;
  if (d.empty()) return s;
  for (double x : d) s.mean += x;
  s.mean /= double(d.size());
  std::sort(d.begin(), d.end());
  s.p95 = d[std::min(d.size() - 1, size_t(0.95 * double(d.size())))];
  s.max = d.back();
  return s;
}

// Poisson without trims: a closed surface (where the cloud closes).
TriangleMesh untrimmedPoisson(const PointCloud& cloud, int depth) {
  PoissonOptions po;
  po.depth = depth;
  po.trim_density = 0;
  po.trim_distance = 0;
  PoissonReport pr;
  return poissonReconstruct(cloud, po, Progress(), pr);
}

// Where to cut a hole whose fill can be held to the truth: every mesh vertex within 1.5 hole radii
// lies within 0.005 of the true surface (scene units), so the surface there is smooth and the
// mesh follows it. A hole across a crease (a box's edge, where a box stands on the ground) is filled
// by a smooth patch that rounds the corner off, up to 0.03 from the truth: that is what a fill can do
// without knowing the crease, not an error of the filler (CI once picked such a site).
std::function<bool(const Eigen::Vector3f&)> smoothSiteOf(const TriangleMesh& mesh, float radius) {
  auto near_truth = std::make_shared<std::vector<bool>>(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    (*near_truth)[i] = sampleSurfaceDistance(mesh.vertices[i].cast<double>()) < 0.005;
  const std::vector<Eigen::Vector3f> vertices = mesh.vertices;
  return [near_truth, vertices, radius](const Eigen::Vector3f& p) {
    if (p.norm() >= 1.5f || sampleSurfaceDistance(p.cast<double>()) >= 0.003) return false;
    for (size_t i = 0; i < vertices.size(); ++i)
      if (!(*near_truth)[i] && (vertices[i] - p).norm() < 1.5f * radius) return false;
    return true;
  };
}

// Points spread evenly on the unit sphere (a Fibonacci spiral), with outward normals when asked.
PointCloud unitSphere(int n, bool normals) {
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    const double z = -1 + 2 * (i + 0.5) / n, phi = i * 2.399963;
    const double r = std::sqrt(1 - z * z);
    c.xyz.emplace_back(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z));
    if (normals) c.normal.push_back(c.xyz.back());
  }
  return c;
}

}  // namespace

class SampleSurface : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("surface");
    SampleOptions opt;
    opt.views = 12;
    writeSyntheticSample(dir_->path() / "scene", opt, Progress());
    Pipeline pipeline;
    project_ = new Project(Project::create(dir_->path() / "project", dir_->path() / "scene" / "images"));
    project_->preset = "fast";
    importKnownCameras(pipeline, *project_, dir_->path() / "scene" / "gt", "colmap", Progress());
    pipeline.runStage(*project_, "dense", {}, Progress());
    pipeline.runStage(*project_, "mesh", {{"depth", 8}}, Progress());
  }
  static void TearDownTestSuite() {
    delete project_;
    delete dir_;
  }
  static TempDir* dir_;
  static Project* project_;
};
TempDir* SampleSurface::dir_ = nullptr;
Project* SampleSurface::project_ = nullptr;

TEST_F(SampleSurface, PoissonMeshLiesOnTheTrueSurface) {
  const TriangleMesh mesh = readMeshPly(project_->meshDir() / "mesh.ply");
  const MeshTopology t = analyseTopology(mesh);
  EXPECT_GT(t.faces, 20000u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  ASSERT_TRUE(mesh.hasColors());
  const DistanceStats d = toTrueSurface(mesh.vertices);
  std::cout << "[ MEASURED ] sample mesh (depth 8): " << t.vertices << " vertices, " << t.faces << " faces, "
            << t.components << " components, " << t.boundary_loops << " holes; distance to the true surface mean "
            << d.mean << " p95 " << d.p95 << " max " << d.max << "\n";
  // Scene units: cameras on a ring of radius 3.2; a depth-8 cell is about 0.03 here.
  EXPECT_LT(d.mean, 0.004);
  EXPECT_LT(d.p95, 0.012);
}

// A rerun meshes the same cloud into the same surface, vertex for vertex: hole ids (and so the fills
// asked for by hand in mesh/hole_edits.json) stay those of the mesh they were chosen on.
TEST_F(SampleSurface, TheSameCloudMeshesToTheSameSurfaceEveryRun) {
  const PointCloud cloud = readCloudPly(project_->denseDir() / "fused.ply");
  PoissonOptions po;
  po.depth = 9;
  std::vector<TriangleMesh> runs;
  for (int k = 0; k < 3; ++k) {
    PoissonReport pr;
    runs.push_back(poissonReconstruct(cloud, po, Progress(), pr));
  }
  std::cout << "[ MEASURED ] sample cloud meshed 3 times at depth 9: " << runs[0].faces.size() << ", " << runs[1].faces.size()
            << ", " << runs[2].faces.size() << " faces\n";
  ASSERT_GT(runs[0].faces.size(), 20000u);
  for (int k = 1; k < 3; ++k) {
    EXPECT_TRUE(runs[k].faces == runs[0].faces) << "run " << k << ": other faces";
    EXPECT_TRUE(runs[k].vertices == runs[0].vertices) << "run " << k << ": other vertices";
  }
}

TEST_F(SampleSurface, HolesCutOnPurposeAreFoundAndFilledOnTheSurface) {
  // An untrimmed Poisson surface is closed; cut three round holes into it where the truth is known.
  TriangleMesh mesh = untrimmedPoisson(readCloudPly(project_->denseDir() / "fused.ply"), 8);
  CleanupReport cr;
  CleanupOptions co;
  cleanMesh(mesh, co, Progress(), cr);
  // Where the ground runs out of the solver's box the surface stays open: that loop is left alone.
  const MeshTopology t0 = analyseTopology(mesh);
  ASSERT_EQ(t0.non_manifold_edges + t0.non_manifold_vertices, 0u);
  // Centres: mesh vertices on the true surface, spread apart.
  const float radius = 0.08f;
  const std::vector<Eigen::Vector3f> centres = cutRoundHoles(mesh, 3, radius, 0.6f, 0.0f, smoothSiteOf(mesh, radius));
  ASSERT_EQ(centres.size(), 3u);
  const std::vector<Hole> all = findHoles(mesh);
  ASSERT_EQ(all.size(), t0.boundary_loops + 3);
  std::vector<Hole> holes;  // the three cut: their centres are the cut centres
  std::vector<int> ids;
  for (const auto& h : all)
    for (const auto& c : centres)
      if ((h.centre.cast<float>() - c).norm() < radius) holes.push_back(h), ids.push_back(h.id);
  ASSERT_EQ(holes.size(), 3u);
  for (const auto& h : holes) {
    std::cout << "[ MEASURED ] cut hole " << h.id << ": " << h.edges() << " edges, perimeter " << h.perimeter
              << " (circle " << 2 * M_PI * radius << "), area " << h.area << " (disc " << M_PI * radius * radius << ")\n";
    EXPECT_NEAR(h.perimeter, 2 * M_PI * radius, 0.5 * 2 * M_PI * radius);
    EXPECT_NEAR(h.area, M_PI * radius * radius, 0.6 * M_PI * radius * radius);
  }
  const size_t before_vertices = mesh.vertices.size();
  const auto fills = fillHoles(mesh, all, ids, FillOptions(), Progress());
  for (const auto& f : fills) EXPECT_TRUE(f.filled) << f.reason;
  const MeshTopology t1 = analyseTopology(mesh);
  EXPECT_EQ(t1.boundary_loops, t0.boundary_loops);
  EXPECT_EQ(t1.non_manifold_edges + t1.non_manifold_vertices, 0u);
  EXPECT_EQ(t1.components, t0.components);
  EXPECT_EQ(t1.euler, t0.euler);
  std::vector<Eigen::Vector3f> patch(mesh.vertices.begin() + long(before_vertices), mesh.vertices.end());
  ASSERT_GT(patch.size(), 10u);
  const DistanceStats d = toTrueSurface(patch);
  std::cout << "[ MEASURED ] patch vertices: " << patch.size() << ", distance to the true surface mean " << d.mean << " max "
            << d.max << "\n";
  EXPECT_LT(d.mean, 0.004);
  EXPECT_LT(d.max, 0.02);
}

TEST_F(SampleSurface, HolesStageListsFillsByHandAndUndoes) {
  // A round hole cut on purpose where the true surface is (the mesh's own holes are wherever the
  // photos did not reach, some of them too ragged to fill).
  TriangleMesh cut = readMeshPly(project_->meshDir() / "mesh.ply");
  const auto centres = cutRoundHoles(cut, 1, 0.08f, 0.6f, 0.3f, smoothSiteOf(cut, 0.08f));
  ASSERT_EQ(centres.size(), 1u);
  writeMeshPly(cut, project_->meshDir() / "mesh.ply");
  Pipeline pipeline;
  auto r = pipeline.runStage(*project_, "holes", {{"auto_fill", false}}, Progress(), /*force=*/true);
  const size_t found = r.summary["holes"].get<size_t>();
  ASSERT_GT(found, 0u);
  EXPECT_EQ(r.summary["filled"].get<size_t>(), 0u);
  const auto listing = nlohmann::json::parse(readTextFile(project_->meshDir() / "holes.json"));
  ASSERT_EQ(listing["holes"].size(), found);
  // The loose pieces the mesh stage dropped are counted with the topology (and are not holes).
  const size_t pieces = project_->stages.at("mesh").summary["removed_small_components"].get<size_t>();
  std::cout << "[ MEASURED ] loose pieces removed by the mesh stage: " << pieces << "; holes " << found << "\n";
  EXPECT_EQ(listing["before"]["small_pieces_removed"].get<size_t>(), pieces);
  int smallest = -1;  // the cut one, by the CLI the GUI's hole tool mirrors
  for (const auto& h : listing["holes"]) {
    const auto c = h.at("centre");
    if ((Eigen::Vector3f(c[0].get<float>(), c[1].get<float>(), c[2].get<float>()) - centres[0]).norm() < 0.08f)
      smallest = h.at("id").get<int>();
  }
  ASSERT_GE(smallest, 0);
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " fill-hole " + project_->dir().string() + " --id " + std::to_string(smallest), &out), 0) << out;
  *project_ = Project::open(project_->dir());
  EXPECT_EQ(project_->stages.at("holes").summary["filled"].get<size_t>(), 1u) << out;
  EXPECT_EQ(project_->stages.at("holes").summary["open_after"].get<size_t>(), found - 1);
  ASSERT_EQ(readHoleEdits(*project_).size(), 1u);
  // A hole that does not exist: a clear message, nothing changed.
  EXPECT_NE(runCommand(cliPath() + " fill-hole " + project_->dir().string() + " --id 99999", &out), 0);
  EXPECT_NE(out.find("hole 99999"), std::string::npos) << out;
  EXPECT_EQ(readHoleEdits(Project::open(project_->dir())).size(), 1u);
  ASSERT_EQ(runCommand(cliPath() + " fill-hole " + project_->dir().string() + " --undo", &out), 0) << out;
  *project_ = Project::open(project_->dir());
  EXPECT_EQ(project_->stages.at("holes").summary["filled"].get<size_t>(), 0u);
  EXPECT_TRUE(readHoleEdits(*project_).empty());
}

TEST_F(SampleSurface, TexturedModelSeenFromAnInputCameraMatchesThePhoto) {
  Pipeline pipeline;
  pipeline.runStage(*project_, "holes", {}, Progress());
  const auto r = pipeline.runStage(*project_, "texture", {}, Progress());
  EXPECT_GT(r.summary["charts"].get<int>(), 0);
  const TriangleMesh mesh = readMeshPly(project_->textureDir() / "model.ply");
  ASSERT_TRUE(mesh.hasTexture());
  ASSERT_EQ(mesh.uvs.size(), 3 * mesh.faces.size());
  const size_t views = denseViewsOf(readColmapText(project_->denseDir() / "sparse")).size();
  ASSERT_GE(views, 3u);
  double worst = 0, coverage_sum = 0;
  for (size_t v = 0; v < views; v += views / 3) {
    double coverage = 0;
    const char* keep = std::getenv("PARALLAX_KEEP_RENDER");
    const double mad = texturedPhotoDifference(*project_, v, &coverage, v == 0 && keep ? fs::path(keep) : fs::path());
    std::cout << "[ MEASURED ] textured model from view " << v << ": mean absolute colour difference " << mad
              << " (0-255) over " << coverage * 100 << " % of the frame\n";
    worst = std::max(worst, mad);
    coverage_sum += coverage;
  }
  EXPECT_LT(worst, 8.0);
  EXPECT_GT(coverage_sum / 3, 0.35);  // the objects and the ground fill about half of each frame, the rest is sky
  // Never black: no face takes colour (0, 0, 0) from nowhere.
  size_t black = 0;
  for (const auto& c : mesh.colors) black += c[0] == 0 && c[1] == 0 && c[2] == 0;
  EXPECT_LT(black, mesh.colors.size() / 1000);
}


TEST_F(SampleSurface, AtlasPagesAreTasksThatDrawWhatOneProcessDraws) {
  // On a copy, with small pages: several page tasks (tasks/texture.pages/), each drawn from its
  // layout file and the photos on it, then merged; against the whole texture in one process.
  Pipeline pipeline;
  pipeline.runStage(*project_, "holes", {}, Progress());
  const fs::path copy = dir_->path() / "paged";
  fs::remove_all(copy);
  fs::copy(project_->dir(), copy, fs::copy_options::recursive);
  Project paged = Project::open(copy);
  const auto r = pipeline.runStage(paged, "texture", {{"max_page_size", 512}}, Progress(), /*force=*/true);
  const size_t page_count = r.summary.at("pages").get<size_t>();
  ASSERT_GE(page_count, 3u) << r.summary.dump();
  EXPECT_FALSE(fs::exists(copy / "tasks")) << "the page tasks are merged and removed";
  // The same in one process, the photos in memory and read through a counter.
  TriangleMesh mesh = readMeshPly(paged.meshDir() / "mesh_filled.ply");
  const std::vector<DenseView> cameras = denseViewsOf(readColmapText(paged.denseDir() / "sparse"));
  std::map<std::string, cv::Mat> photos;
  for (const auto& v : cameras) photos[v.name] = cv::imread((paged.denseDir() / "images" / v.name).string(), cv::IMREAD_COLOR);
  std::mutex m;
  std::map<std::string, int> reads;
  const PhotoSource counted = [&](const std::string& name) {
    std::lock_guard<std::mutex> lock(m);
    ++reads[name];
    return photos.at(name);
  };
  std::vector<FacesSeen> seen;
  for (const auto& v : cameras) seen.push_back(facesSeenBy(mesh, v, TextureOptions().min_cos));
  TextureOptions o;
  o.page_size = 512;
  TextureReport report;
  const std::vector<TexturePage> layout = layoutTexture(mesh, cameras, seen, o, counted, Progress(), report);
  ASSERT_EQ(layout.size(), page_count);
  for (const auto& [name, n] : reads) EXPECT_EQ(n, 1) << name << ": a photo is read once to lay the pages out";
  size_t photos_on_pages = 0, differing = 0;
  for (size_t p = 0; p < layout.size(); ++p) {
    // A page's layout survives its file; drawing it reads each of its photos once.
    EXPECT_EQ(serializeTexturePage(parseTexturePage(serializeTexturePage(layout[p]), "page")), serializeTexturePage(layout[p]));
    reads.clear();
    const cv::Mat here = drawTexturePage(layout[p], counted, Progress());
    EXPECT_EQ(reads.size(), layout[p].photos.size());
    for (const auto& [name, n] : reads) EXPECT_EQ(n, 1) << name << " on page " << p;
    photos_on_pages += layout[p].photos.size();
    const cv::Mat task = cv::imread((copy / "texture" / mesh.pages[p]).string(), cv::IMREAD_COLOR);
    ASSERT_EQ(task.size(), here.size()) << mesh.pages[p];
    cv::Mat diff;
    cv::absdiff(task, here, diff);
    differing += size_t(cv::countNonZero(diff.reshape(1)));
  }
  std::cout << "[ MEASURED ] " << page_count << " atlas pages of 512 px as tasks: " << report.charts << " charts, "
            << double(photos_on_pages) / double(page_count) << " of " << cameras.size() << " photos per page on average, "
            << differing << " pixel values differ from the one-process texture\n";
  EXPECT_EQ(differing, 0u);
  const TriangleMesh model = readMeshPly(copy / "texture" / "model.ply");
  ASSERT_EQ(model.uvs.size(), mesh.uvs.size());
  for (size_t i = 0; i < mesh.uvs.size(); ++i) ASSERT_LT((model.uvs[i] - mesh.uvs[i]).norm(), 1e-6f) << "corner " << i;
}

TEST(TexturePageFile, DamagedOrForeignBytesAreRefusedWithTheFileNamed) {
  TexturePage page;
  page.side = 64;
  page.photos = {"a.png", "b.png"};
  PageChart c;
  c.photo = 1, c.x = 3, c.y = 4, c.w = 10, c.h = 12, c.px = 20, c.py = 30;
  c.points = {{3, 4}, {12, 4}, {3, 15}};
  c.offsets = {{1, 2, 3}, {4, 5, 6}, {-7, -8, -9}};
  c.faces = {{0, 1, 2}};
  page.charts.push_back(c);
  page.cells.push_back({0, 0, {10, 20, 30}});
  const std::string bytes = serializeTexturePage(page);
  const TexturePage back = parseTexturePage(bytes, "page_0.layout");
  EXPECT_EQ(back.photos, page.photos);
  ASSERT_EQ(back.charts.size(), 1u);
  EXPECT_EQ(back.charts[0].points[1], c.points[1]);
  EXPECT_EQ(back.charts[0].faces[0], c.faces[0]);
  EXPECT_EQ(back.charts[0].offsets[2], c.offsets[2]);
  const auto refused = [](const std::string& b) {
    try {
      parseTexturePage(b, "tasks/texture.pages/page_0.layout");
      return std::string("accepted");
    } catch (const Error& e) {
      return std::string(e.what());
    }
  };
  for (size_t cut : {size_t(0), size_t(5), size_t(40), bytes.size() / 2, bytes.size() - 1}) {
    const std::string why = refused(bytes.substr(0, cut));
    EXPECT_NE(why.find("page_0.layout"), std::string::npos) << why;
    EXPECT_NE(why.find("run texture again"), std::string::npos) << why;
  }
  std::string foreign = bytes;
  foreign[6] = '9';
  EXPECT_NE(refused(foreign).find("another version"), std::string::npos) << refused(foreign);
  std::string outside = bytes;
  const int32_t far = 60;  // chart's page x: 60 + 10 > 64
  std::memcpy(&outside[bytes.find("b.png") + 5 + 4 + 5 * 4], &far, 4);
  EXPECT_NE(refused(outside).find("outside its page"), std::string::npos) << refused(outside);
  EXPECT_NE(refused(bytes + "x").find("after its end"), std::string::npos);
  TexturePage bare = page;  // a chart with no faces and a page with no cells: empty lists read back
  bare.charts[0].faces.clear();
  bare.cells.clear();
  EXPECT_EQ(parseTexturePage(serializeTexturePage(bare), "bare").charts.at(0).faces.size(), 0u);
  TexturePage stray = page;
  stray.charts[0].faces[0] = {0, 1, 3};  // the chart has 3 points
  EXPECT_NE(refused(serializeTexturePage(stray)).find("not its chart's"), std::string::npos) << refused(serializeTexturePage(stray));
}

TEST_F(SampleSurface, ExportsOpenInAssimpMeshLabAndBlender) {
  Pipeline pipeline;
  pipeline.runStage(*project_, "holes", {}, Progress());
  pipeline.runStage(*project_, "texture", {}, Progress());
  const auto r = pipeline.runStage(*project_, "export", {{"stl", true}, {"fbx", true}}, Progress());
  const TriangleMesh model = readMeshPly(project_->textureDir() / "model.ply");
  const fs::path dir = project_->exportDir();
  std::map<std::string, nlohmann::json> files;
  for (const auto& f : r.summary["files"]) files[f["file"].get<std::string>()] = f;
  for (const char* name : {"model.ply", "model.obj", "model.glb", "model.stl", "model.fbx", "model.mtl", "texture_0.png"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  // assimp reads every export back with the same faces (and, for the shared-vertex PLY, vertices).
  for (const char* name : {"model.ply", "model.obj", "model.glb", "model.stl", "model.fbx"}) {
    const ImportedCounts c = reimportCounts(dir / name);
    EXPECT_EQ(c.faces, model.faces.size()) << name;
    std::cout << "[ MEASURED ] assimp reads " << name << ": " << c.meshes << " meshes, " << c.vertices << " vertices, "
              << c.faces << " faces, " << c.embedded_textures << " embedded textures\n";
  }
  EXPECT_EQ(reimportCounts(dir / "model.ply").vertices, model.vertices.size());
  EXPECT_EQ(reimportCounts(dir / "model.glb").embedded_textures, model.pages.size());
  // Issue 35: upright. These cameras are the renderer's, whose frame has +Z up and the ground disc
  // at z = 0: the export keeps +Z up within 2 degrees and puts the ground at height 0.
  const nlohmann::json& o = r.summary["orientation"];
  ASSERT_TRUE(fs::exists(dir / "orientation.json"));
  EXPECT_EQ(o["method"].get<std::string>(), "floor");
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = o["rotation"][i][j].get<double>();
  const Eigen::Vector3d origin(o["origin"][0].get<double>(), o["origin"][1].get<double>(), o["origin"][2].get<double>());
  const double tilt = std::acos(std::clamp((R * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0)) * 180 / M_PI;
  std::vector<float> heights;
  for (const auto& v : readMeshPly(dir / "model.ply").vertices) heights.push_back(v.z());
  std::sort(heights.begin(), heights.end());
  const float low = heights[heights.size() / 100];
  std::cout << "[ MEASURED ] export upright: +Z " << tilt << " deg from the truth's up; the lowest 1 % of the vertices at "
            << low << ", a point of the true ground at " << (R * (Eigen::Vector3d(0.5, -0.7, 0) - origin)).z() << "\n";
  EXPECT_LT(tilt, 2.0);
  EXPECT_NEAR((R * (Eigen::Vector3d(0.5, -0.7, 0) - origin)).z(), 0.0, 0.01);
  EXPECT_NEAR(low, 0.0, 0.02);
  EXPECT_GE(reimportCounts(dir / "model.obj").textured_materials, 1u);

  if (!haveClient("meshlabserver") || !haveClient("xvfb-run")) {
    if (inCI()) FAIL() << "meshlabserver missing in CI (packaging/install-deps.sh installs meshlab)";
    std::cout << "[ SKIPPED  ] MeshLab part: meshlabserver or xvfb-run not installed\n";
  } else {
    size_t v = 0, f = 0;
    std::string log;
    ASSERT_TRUE(meshlabCounts(dir / "model.ply", dir_->path(), &v, &f, &log)) << log;
    EXPECT_EQ(v, model.vertices.size());
    EXPECT_EQ(f, model.faces.size());
    // Debian's MeshLab 2020.09 aborts on every OBJ, even one triangle (an assertion in vcglib's
    // import_obj.h; Debian bug 1054006). The OBJ check runs when this MeshLab can read a trivial OBJ.
    const fs::path tiny = dir_->path() / "tiny.obj";
    writeTextAtomic(tiny, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    size_t tv = 0, tf = 0;
    if (meshlabCounts(tiny, dir_->path(), &tv, &tf, &log)) {
      ASSERT_TRUE(meshlabCounts(dir / "model.obj", dir_->path(), &v, &f, &log)) << log;
      EXPECT_EQ(v, files["model.obj"]["vertices"].get<size_t>());
      EXPECT_EQ(f, model.faces.size());
    } else {
      std::cout << "[ SKIPPED  ] MeshLab OBJ part: this meshlabserver aborts on a one-triangle OBJ (Debian bug 1054006)\n";
    }
  }

  if (!haveClient("blender")) {
    if (inCI()) FAIL() << "blender missing in CI (packaging/install-deps.sh installs it)";
    std::cout << "[ SKIPPED  ] Blender part: blender not installed\n";
    return;
  }
  for (const char* name : {"model.obj", "model.glb"}) {
    const nlohmann::json b = blenderCounts(dir / name);
    ASSERT_FALSE(b.contains("error")) << name << ": " << b["error"];
    std::cout << "[ MEASURED ] Blender reads " << name << ": " << b.dump() << "\n";
    EXPECT_EQ(b["faces"].get<size_t>(), model.faces.size()) << name;
    EXPECT_FALSE(b["images"].empty()) << name << ": no texture image attached";
  }
  const nlohmann::json ply = blenderCounts(dir / "model.ply");
  EXPECT_EQ(ply.value("faces", size_t(0)), model.faces.size());
  EXPECT_TRUE(ply.value("colours", false)) << "Blender dropped the PLY's vertex colours";
  // The clouds, as tiny triangles, keep their colours in Blender 3.4.
  // (This project has known cameras and so no sparse points: only the dense cloud; the CLI test's
  // project checks the sparse one.)
  for (const char* name : {"dense_cloud_blender.ply"}) {
    ASSERT_TRUE(fs::exists(dir / name)) << name;
    const nlohmann::json b = blenderCounts(dir / name);
    EXPECT_TRUE(b.value("colours", false)) << name << ": " << b.dump();
    EXPECT_EQ(b.value("faces", size_t(0)), files[name]["faces"].get<size_t>()) << name;
  }
}

TEST(SurfaceHoles, FillingHolesCutInAClosedSurfaceMakesItWatertightAgain) {
  TriangleMesh mesh = untrimmedPoisson(unitSphere(20000, true), 7);
  const MeshTopology t0 = analyseTopology(mesh);
  ASSERT_TRUE(t0.watertight());
  EXPECT_EQ(t0.euler, 2);
  const std::vector<Eigen::Vector3f> centres{{1, 0, 0}, {0, 0, 1}, {-0.6f, -0.8f, 0}};
  std::vector<bool> keep(mesh.faces.size(), true);
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    for (const auto& c : centres)
      for (int k = 0; k < 3; ++k)
        if ((mesh.vertices[mesh.faces[f][k]].normalized() - c).norm() < 0.25f) keep[f] = false;
  mesh.keepFaces(keep);
  CleanupReport cr;
  cleanMesh(mesh, CleanupOptions(), Progress(), cr);
  const auto holes = findHoles(mesh);
  ASSERT_EQ(holes.size(), 3u);
  EXPECT_EQ(analyseTopology(mesh).euler, 2 - 3);
  const size_t before = mesh.vertices.size();
  for (const auto& f : fillHoles(mesh, holes, {0, 1, 2}, FillOptions(), Progress())) EXPECT_TRUE(f.filled) << f.reason;
  const MeshTopology t1 = analyseTopology(mesh);
  EXPECT_TRUE(t1.watertight());
  EXPECT_EQ(t1.euler, 2);
  EXPECT_EQ(t1.components, 1u);
  double worst = 0;
  for (size_t v = before; v < mesh.vertices.size(); ++v) worst = std::max(worst, std::abs(double(mesh.vertices[v].norm()) - 1.0));
  std::cout << "[ MEASURED ] sphere: " << mesh.vertices.size() - before << " patch vertices, farthest " << worst << " from the sphere\n";
  EXPECT_GT(mesh.vertices.size(), before);
  EXPECT_LT(worst, 0.01);  // faired, the patch bulges with the sphere (a flat cap would be 0.03 off at its middle)
}

// A smooth patch that would cut another surface (a small plate hovering just above the hole, between
// the flat cap and the sphere) is replaced by a flatter one instead of being refused.
TEST(SurfaceHoles, APatchThatWouldCutTheSurfaceGivesWayToAFlatterOne) {
  TriangleMesh sphere = untrimmedPoisson(unitSphere(20000, true), 7);
  std::vector<bool> keep(sphere.faces.size(), true);
  for (size_t f = 0; f < sphere.faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if ((sphere.vertices[sphere.faces[f][k]].normalized() - Eigen::Vector3f(0, 0, 1)).norm() < 0.25f) keep[f] = false;
  sphere.keepFaces(keep);
  CleanupReport cr;
  cleanMesh(sphere, CleanupOptions(), Progress(), cr);
  float rim_top = 0;
  for (const auto& h : findHoles(sphere))
    for (int v : h.loop) rim_top = std::max(rim_top, sphere.vertices[v].z());
  ASSERT_GT(rim_top, 0.95f);
  ASSERT_LT(rim_top, 0.985f);
  auto fillTop = [](TriangleMesh mesh, float* highest) {
    const auto holes = findHoles(mesh);
    int id = -1;  // the sphere's hole (the plate's own rim is a hole too, of four edges)
    for (const auto& h : holes)
      if (h.centre.z() > 0.9 && h.edges() > 4) id = h.id;
    EXPECT_GE(id, 0);
    const size_t before = mesh.vertices.size();
    const FillResult r = fillHoles(mesh, holes, {id}, FillOptions(), Progress()).at(0);
    *highest = 0;
    for (size_t v = before; v < mesh.vertices.size(); ++v) *highest = std::max(*highest, mesh.vertices[v].z());
    return r;
  };
  float highest = 0;
  const FillResult alone = fillTop(sphere, &highest);
  EXPECT_TRUE(alone.filled) << alone.reason;
  EXPECT_EQ(alone.method, "smooth");
  EXPECT_GT(highest, 0.99f);  // the faired cap follows the sphere up to its top
  // The plate: two triangles at z = 0.99, 0.4 wide, across the smooth cap (which passes z = 0.99 at
  // radius 0.14) and above the flat one.
  TriangleMesh with_plate = sphere;
  const int base = int(with_plate.vertices.size());
  for (const auto& [x, y] : std::vector<std::pair<float, float>>{{-0.2f, -0.2f}, {0.2f, -0.2f}, {0.2f, 0.2f}, {-0.2f, 0.2f}})
    with_plate.vertices.emplace_back(x, y, 0.99f);
  with_plate.faces.emplace_back(base, base + 1, base + 2);
  with_plate.faces.emplace_back(base, base + 2, base + 3);
  if (with_plate.hasColors()) with_plate.colors.resize(with_plate.vertices.size(), {128, 128, 128});
  with_plate.computeVertexNormals();
  const FillResult flatter = fillTop(with_plate, &highest);
  std::cout << "[ MEASURED ] hole under a plate: filled " << flatter.filled << " by the " << flatter.method
            << " patch, highest new vertex z " << highest << " (rim " << rim_top << ", plate 0.99)\n";
  EXPECT_TRUE(flatter.filled) << flatter.reason;
  EXPECT_NE(flatter.method, "smooth");
  EXPECT_LT(highest, 0.99f);
}

TEST(SurfaceBadInput, EmptyCloudNoNormalsNonManifoldMesh) {
  PointCloud empty;
  PoissonReport pr;
  EXPECT_THROW(poissonReconstruct(empty, PoissonOptions(), Progress(), pr), Error);
  // No normals and no cameras: estimated and oriented by the tangent-plane MST, then meshed.
  PointCloud sphere = unitSphere(4000, false);
  EXPECT_THROW(poissonReconstruct(sphere, PoissonOptions(), Progress(), pr), Error);
  ensureNormals(sphere, {}, {}, 16, pr);
  EXPECT_EQ(pr.normals_oriented_by, "tangent-plane MST");
  PoissonOptions po;
  po.depth = 6;
  const TriangleMesh m = poissonReconstruct(sphere, po, Progress(), pr);
  double mean = 0;
  for (const auto& v : m.vertices) mean += std::abs(v.norm() - 1.0);
  EXPECT_LT(mean / double(m.vertices.size()), 0.02);
  // A non-manifold mesh (three faces on one edge, a bow-tie vertex) is repaired before holes are sought.
  TriangleMesh bad;
  bad.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {-1, 0, 0}, {-1, -1, 0}};
  bad.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {0, 5, 6}};
  EXPECT_GT(analyseTopology(bad).non_manifold_edges, 0u);
  EXPECT_THROW(findHoles(bad), Error);
  CleanupReport cr;
  repairManifold(bad, cr);
  const MeshTopology t = analyseTopology(bad);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  EXPECT_NO_THROW(findHoles(bad));
}

TEST(SurfaceBadInput, EmptyCloudFileNoCamerasUnwritableExport) {
  TempDir dir("surfbad");
  // An empty cloud file: the message names it.
  writeCloudPly(PointCloud(), dir / "empty.ply");
  Pipeline pipeline;
  const auto params = pipeline.find("mesh")->schema().resolve(Preset::Balanced, {});
  try {
    meshCloudFile(dir / "empty.ply", params, dir / "mesh.ply", Progress());
    FAIL() << "an empty cloud was meshed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "mesh.ply"));
  // Texturing with no photos.
  TriangleMesh tri;
  tri.vertices = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  tri.faces = {{0, 1, 2}};
  TextureReport report;
  try {
    textureMesh(tri, {}, TextureOptions(), Progress(), report);
    FAIL() << "textured without photos";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no registered photos"), std::string::npos) << e.what();
  }
  // An export path that cannot be written (its folder is a file): a clear message, and a file
  // already exported elsewhere stays as it was.
  writeTextAtomic(dir / "blocker", "not a folder");
  for (const std::string fmt : {"ply", "obj", "glb", "stl"}) {
    try {
      exportMesh(tri, {}, fmt, dir / "blocker" / ("model." + fmt));
      FAIL() << fmt << " written under a file";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("blocker"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(readTextFile(dir / "blocker"), "not a folder");
  // The texture stage on a project without registered cameras.
  Project p = Project::create(dir / "p", dir.path());
  writeMeshPly(tri, p.meshDir() / "mesh_filled.ply");
  try {
    pipeline.find("texture")->run(p, pipeline.find("texture")->schema().resolve(Preset::Balanced, {}), Progress());
    FAIL() << "textured without cameras";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("run dense first"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(p.textureDir()));
}

TEST(SurfaceBadInput, SelfIntersectingMeshIsReportedNotTrusted) {
  // Two squares through each other: the holes stage says so and still lists both rims.
  TriangleMesh m;
  m.vertices = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}, {0, -0.5f, -1}, {0, 0.5f, -1}, {0, 0.5f, 1}, {0, -0.5f, 1}};
  m.faces = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
  EXPECT_GT(countSelfIntersections(m, 100), 0u);
  TempDir dir("selfx");
  Pipeline pipeline;
  const auto s = processHoles(m, {}, pipeline.find("holes")->schema().resolve(Preset::Balanced, {{"auto_fill", false}}), dir.path(),
                              Progress());
  EXPECT_GT(s["self_intersections"].get<size_t>(), 0u);
  EXPECT_EQ(s["holes"].get<size_t>(), 2u);
  const auto listing = nlohmann::json::parse(readTextFile(dir / "holes.json"));
  EXPECT_GT(listing["self_intersections"].get<size_t>(), 0u);
  // A clean surface reports none.
  EXPECT_EQ(countSelfIntersections(untrimmedPoisson(unitSphere(4000, true), 5), 10), 0u);
}

