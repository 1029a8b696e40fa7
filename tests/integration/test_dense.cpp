// Dense reconstruction of the built-in sample, whose true surface is known exactly: accuracy and
// completeness, resume after SIGKILL, COLMAP reading our workspace, and bad input.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "eval/cloud_eval.h"
#include "eval/synthetic_scene.h"
#include "geometry/pose_estimation.h"
#include "io/image_codec.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "io/ply_mesh.h"
#include "mesh/triangle_mesh.h"
#include "mvs/dense_reconstructor.h"
#include "mvs/fusion.h"
#include "mvs/patch_file.h"
#include "mvs/view_mask.h"
#include "scene/oriented_box.h"
#include "pipeline/known_cameras_project.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {

// Scene units: the ring of cameras has radius 3.2; one pixel at the objects is about 5 mm.
constexpr double kTau1 = 0.01, kTau2 = 0.02;

Project knownCamerasProject(const fs::path& sample, const fs::path& dir) {
  Pipeline pipeline;
  Project p = Project::create(dir, sample / "images");
  importKnownCameras(pipeline, p, sample / "gt", "colmap", Progress());
  return p;
}

bool anyTempFiles(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  return false;
}

}  // namespace

class SampleDense : public ::testing::Test {
 protected:
  // Accuracy against the true surface, completeness against the surface the true cameras see (a
  // ray every 4 pixels), and normals: the same bounds for every dense method.
  static CloudEvaluation againstTheTruth(const PointCloud& cloud) {
    std::vector<double> acc(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) acc[i] = sampleSurfaceDistance(cloud.xyz[i].cast<double>());
    PointCloud truth;
    for (const auto& X : sampleSurfacePoints(readColmapText(scene() / "gt"), 4)) truth.xyz.push_back(X.cast<float>());
    const std::vector<double> comp = nearestDistances(truth, cloud);
    return evaluateCloudDistances(acc, comp, {kTau1, kTau2});
  }

  static void expectCloudOnTheTrueSurface(const PointCloud& cloud, const std::string& method) {
    ASSERT_GT(cloud.size(), 100000u);
    ASSERT_TRUE(cloud.hasNormals() && cloud.hasColors());
    const CloudEvaluation ev = againstTheTruth(cloud);
    std::cout << "[ MEASURED ] sample dense, " << method << ": " << cloud.size() << " points, accuracy median " << ev.accuracy_median
              << " mean " << ev.accuracy_mean << " p90 " << ev.accuracy_p90 << "; precision/completeness/F at "
              << kTau1 << ": " << ev.scores[0].precision << " / " << ev.scores[0].completeness << " / " << ev.scores[0].fscore
              << ", at " << kTau2 << ": " << ev.scores[1].precision << " / " << ev.scores[1].completeness << " / "
              << ev.scores[1].fscore << "\n";
    EXPECT_LT(ev.accuracy_median, 0.004) << method;
    EXPECT_GT(ev.scores[0].precision, 0.85) << method;
    EXPECT_GT(ev.scores[1].precision, 0.9) << method;
    EXPECT_GT(ev.scores[0].completeness, 0.62) << method;  // PatchMatch 0.69: the truth includes surface seen by fewer than 3 views
    EXPECT_GT(ev.scores[1].completeness, 0.67) << method;  // PatchMatch 0.74
    // Normals point the right way: on the ground disc (z near 0, inside the objects' footprint-free
    // ring) they are close to +z.
    int ground = 0, up = 0;
    for (size_t i = 0; i < cloud.size(); ++i) {
      const auto& X = cloud.xyz[i];
      if (std::abs(X.z()) < 0.01f && X.head<2>().norm() > 1.4f && X.head<2>().norm() < 2.4f) {
        ++ground;
        up += cloud.normal[i].z() > 0.9f;
      }
    }
    ASSERT_GT(ground, 1000) << method;
    EXPECT_GT(double(up) / ground, 0.9) << method;
  }

  static void SetUpTestSuite() {
    dir_ = new TempDir("dense");
    SampleOptions opt;
    opt.views = 12;
    writeSyntheticSample(dir_->path() / "scene", opt, Progress());
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path scene() { return dir_->path() / "scene"; }
  static TempDir* dir_;
};
TempDir* SampleDense::dir_ = nullptr;

TEST_F(SampleDense, KnownCamerasCloudMatchesTheTrueSurface) {
  Project p = knownCamerasProject(scene(), dir_->path() / "known");
  EXPECT_EQ(p.stages.at("sfm").status, "provided");
  Pipeline pipeline;
  const auto r = pipeline.runStage(p, "dense", {}, Progress());
  EXPECT_EQ(r.summary["depth_maps"].get<int>(), 12);
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  expectCloudOnTheTrueSurface(cloud, "PatchMatch");
  // COLMAP's workspace layout.
  for (const char* f : {"sparse/cameras.txt", "sparse/images.txt", "stereo/patch-match.cfg", "stereo/fusion.cfg", "summary.json",
                        "images/view_000.png", "stereo/depth_maps/view_000.png.photometric.bin",
                        "stereo/depth_maps/view_000.png.geometric.bin", "stereo/normal_maps/view_000.png.geometric.bin"})
    EXPECT_TRUE(fs::exists(p.denseDir() / f)) << f;
  EXPECT_FALSE(anyTempFiles(p.denseDir()));
  // Up to date: skipped; forced: the same cloud, byte for byte (deterministic), every depth map reused.
  EXPECT_TRUE(pipeline.runStage(p, "dense", {}, Progress()).skipped);
  const std::string before = readTextFile(p.denseDir() / "fused.ply");
  const auto again = pipeline.runStage(p, "dense", {}, Progress(), /*force=*/true);
  EXPECT_EQ(again.summary["depth_maps_reused"].get<int>(), 12);
  EXPECT_EQ(readTextFile(p.denseDir() / "fused.ply"), before);

}

// Issue 33: the same scene photographed darker (grey levels x 0.15, 8 bits as rendered) gives the
// same cloud: completeness against the truth at least 95 % of the bright photos', colours the
// dark photos' own (invariance is for decisions, not colours).
TEST_F(SampleDense, DarkPhotosGiveTheSameCompleteness) {
  SampleOptions opt;
  opt.views = 12;
  opt.exposure = 0.15;
  writeSyntheticSample(dir_->path() / "dark_scene", opt, Progress());
  Pipeline pipeline;
  Project bright = knownCamerasProject(scene(), dir_->path() / "bright");
  pipeline.runStage(bright, "dense", {}, Progress());
  Project dark = knownCamerasProject(dir_->path() / "dark_scene", dir_->path() / "dark");
  const auto r = pipeline.runStage(dark, "dense", {}, Progress());
  const PointCloud b = readCloudPly(bright.denseDir() / "fused.ply"), d = readCloudPly(dark.denseDir() / "fused.ply");
  const CloudEvaluation eb = againstTheTruth(b), ed = againstTheTruth(d);
  double grey_b = 0, grey_d = 0;
  for (const auto& c : b.rgb) grey_b += (c[0] + c[1] + c[2]) / 3.0;
  for (const auto& c : d.rgb) grey_d += (c[0] + c[1] + c[2]) / 3.0;
  grey_b /= b.size();
  grey_d /= d.size();
  std::cout << "[ MEASURED ] sample at exposure 0.15: " << d.size() << " points (bright " << b.size() << "), completeness at "
            << kTau1 << " " << ed.scores[0].completeness << " (bright " << eb.scores[0].completeness << "), mean colour " << grey_d
            << " (bright " << grey_b << "); pixels " << r.summary["pixels"]["total"].dump() << "\n";
  EXPECT_GE(ed.scores[0].completeness, 0.95 * eb.scores[0].completeness);
  EXPECT_GE(ed.scores[0].precision, eb.scores[0].precision - 0.02);
  EXPECT_NEAR(grey_d, 0.15 * grey_b, 0.03 * grey_b);
}

// The second method, PMVS, on the same project and at the same bounds; its patch file lists every
// point's matching photos; a rerun reuses the cluster task and gives the same cloud.
TEST_F(SampleDense, PmvsCloudMatchesTheTrueSurface) {
  Project p = knownCamerasProject(scene(), dir_->path() / "pmvs");
  Pipeline pipeline;
  const auto r = pipeline.runStage(p, "dense", {{"method", "pmvs"}}, Progress());
  EXPECT_EQ(r.summary["method"], "pmvs");
  EXPECT_EQ(r.summary["depth_maps"].get<int>(), 12);
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  expectCloudOnTheTrueSurface(cloud, "PMVS");
  const std::vector<Patch> patches = readPatchFile(p.denseDir() / "patches.patch");
  ASSERT_EQ(patches.size(), cloud.size());
  for (const Patch& q : patches) {
    ASSERT_GE(q.good.size(), 3u);
    ASSERT_NEAR(q.normal.norm(), 1.0, 1e-6);
  }
  EXPECT_FALSE(anyTempFiles(p.denseDir()));
  const std::string before = readTextFile(p.denseDir() / "fused.ply");
  const auto again = pipeline.runStage(p, "dense", {{"method", "pmvs"}}, Progress(), /*force=*/true);
  EXPECT_EQ(again.summary["depth_maps_reused"].get<int>(), 1);
  EXPECT_TRUE(readTextFile(p.denseDir() / "fused.ply") == before) << "the reused cluster gave another cloud";
  // Progress comes per round; a cancel mid-run (other parameters, so nothing is reused) leaves the
  // project as it was.
  const std::string json_before = readTextFile(p.dir() / "project.json");
  CancelToken token;
  std::vector<std::string> messages;
  Progress progress([&](double, const std::string& m) { messages.push_back(m); if (messages.size() == 40) token.cancel(); }, token);
  EXPECT_THROW(pipeline.runStage(p, "dense", {{"method", "pmvs"}, {"pmvs_rounds", 2}}, progress), Cancelled);
  EXPECT_GE(messages.size(), 40u);
  EXPECT_TRUE(std::any_of(messages.begin(), messages.end(), [](const std::string& m) { return m.find("seeds from view") != std::string::npos; }));
  EXPECT_EQ(readTextFile(p.dir() / "project.json"), json_before);
  EXPECT_TRUE(readTextFile(p.denseDir() / "fused.ply") == before);
  EXPECT_FALSE(anyTempFiles(p.denseDir()));
}

TEST_F(SampleDense, FromOwnSparseModelAndReadByColmapFusion) {
  // Photos -> sparse -> dense through the pipeline; then COLMAP's own CPU fusion reads our depth
  // and normal maps. (COLMAP picks the views to fuse from the sparse points, so this uses our SfM.)
  Project p = runAll(scene() / "images", dir_->path() / "sfm", {{"dense", {{"max_image_size", 400}}}}, "balanced", "dense");
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  EXPECT_GT(cloud.size(), 30000u);
  // The SfM frame is not the true one: align it by the cameras before measuring.
  const Reconstruction ours = readColmapText(p.sparseDir()), truth = readColmapText(scene() / "gt");
  size_t matched = 0;
  const Similarity sim = similarityToTruth(ours, truth, &matched);
  ASSERT_EQ(matched, 12u);
  auto medianError = [&](const PointCloud& c) {
    std::vector<double> d(c.size());
    for (size_t i = 0; i < c.size(); ++i) d[i] = sampleSurfaceDistance(sim.apply(c.xyz[i].cast<double>()));
    if (d.empty()) return 1e9;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  };
  const double ours_median = medianError(cloud);
  std::cout << "[ MEASURED ] sample from own SfM at 400 px: " << cloud.size() << " points, median error " << ours_median << "\n";
  EXPECT_LT(ours_median, 0.006);
  // `render PROJECT` shows the dense cloud: far more of the picture is covered than by the sparse one.
  auto covered = [](const fs::path& png) {
    const cv::Mat img = cv::imread(png.string());
    long n = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
        n += std::abs(c[0] - 33) + std::abs(c[1] - 28) + std::abs(c[2] - 26) >= 24;  // not the background
      }
    return img.empty() ? 0.0 : double(n) / img.total();
  };
  {
    std::string out;
    const fs::path dense_png = dir_->path() / "dense.png", sparse_png = dir_->path() / "sparse.png";
    ASSERT_EQ(runCommand("env -u DISPLAY " + cliPath() + " render " + p.dir().string() + " --out " + dense_png.string() +
                             " --no-cameras --point-size 2 --size 640x480", &out), 0) << out;
    ASSERT_EQ(runCommand("env -u DISPLAY " + cliPath() + " render " + p.sparseDir().string() + " --out " + sparse_png.string() +
                             " --no-cameras --point-size 2 --size 640x480", &out), 0) << out;
    const double d = covered(dense_png), sp = covered(sparse_png);
    std::cout << "[ MEASURED ] rendered coverage: dense " << d << ", sparse " << sp << "\n";
    EXPECT_GT(d, 0.15);
    EXPECT_GT(d, 2 * sp);
  }
  if (runCommand("command -v colmap") == 0) {
    std::string out;
    const fs::path colmap_ply = dir_->path() / "colmap_fused.ply";
    const int rc = runCommand("QT_QPA_PLATFORM=offscreen colmap stereo_fusion --workspace_path " + p.denseDir().string() +
                                  " --workspace_format COLMAP --input_type geometric --StereoFusion.max_normal_error " +
                                  std::to_string(FusionOptions().max_normal_deg) + " --StereoFusion.min_num_pixels " +
                                  std::to_string(FusionOptions().min_views) + " --output_path " + colmap_ply.string(), &out);
    ASSERT_EQ(rc, 0) << out;
    const PointCloud theirs = readCloudPly(colmap_ply);
    std::cout << "[ MEASURED ] colmap stereo_fusion on our maps (our normal and view thresholds): " << theirs.size() << " points\n";
    EXPECT_GT(theirs.size(), cloud.size() / 4);
    EXPECT_LT(medianError(theirs), 0.008);  // COLMAP put the points on the true surface too
  } else if (inCI()) {
    FAIL() << "colmap is not installed (packaging/install-deps.sh installs it)";
  } else {
    std::cout << "[   NOTE   ] colmap not installed: skipped the stereo_fusion-reads-our-maps check\n";
  }
}

TEST_F(SampleDense, KilledRunResumesWithTheSameCloud) {
  // An uninterrupted run, then a run killed (SIGKILL) after some depth maps were written, rerun.
  Project a = knownCamerasProject(scene(), dir_->path() / "whole");
  const std::string flags = " -q --dense.max_image_size 320 --dense.geometric_iterations 1";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " dense " + a.dir().string() + flags, &out), 0) << out;
  const std::string whole = readTextFile(a.denseDir() / "fused.ply");

  Project b = knownCamerasProject(scene(), dir_->path() / "killed");
  const std::string json_before = readTextFile(b.jsonPath());
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", (cliPath() + " dense " + b.dir().string() + flags + " >/dev/null 2>&1").c_str(), (char*)nullptr);
    _exit(127);
  }
  // Wait for the fourth finished depth map, then kill the whole process group of the shell.
  const fs::path tasks = b.denseDir() / ".tasks";
  int finished = 0;
  for (int i = 0; i < 6000 && finished < 4; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    finished = 0;
    if (fs::exists(tasks))
      for (const auto& e : fs::directory_iterator(tasks)) finished += e.path().extension() == ".photometric";
  }
  ASSERT_GE(finished, 4);
  runCommand("pkill -KILL -f 'parallax-cli dense " + b.dir().string() + "'");
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_FALSE(fs::exists(b.denseDir() / "fused.ply"));
  EXPECT_EQ(readTextFile(b.jsonPath()), json_before);  // the project does not claim a dense cloud
  ASSERT_EQ(runCommand(cliPath() + " dense " + b.dir().string() + flags, &out), 0) << out;
  const auto summary = nlohmann::json::parse(readTextFile(b.denseDir() / "summary.json"));
  EXPECT_GE(summary["depth_maps_reused"].get<int>(), 4);
  EXPECT_EQ(readTextFile(b.denseDir() / "fused.ply"), whole);
  EXPECT_FALSE(anyTempFiles(b.dir()));
}

TEST_F(SampleDense, BadInputGetsClearMessages) {
  std::string out;
  // A project without registered cameras.
  {
    const fs::path proj = dir_->path() / "nosfm";
    ASSERT_EQ(runCommand(cliPath() + " new " + proj.string() + " --images " + (scene() / "images").string(), &out), 0) << out;
    EXPECT_EQ(runCommand(cliPath() + " dense " + proj.string(), &out), 1);
    EXPECT_NE(out.find("needs 'import' to run first"), std::string::npos) << out;
    // A model with no registered cameras, given to the dense reconstruction directly.
    try {
      reconstructDense(Reconstruction(), scene() / "images", dir_->path() / "empty_ws", DenseOptions(), Progress());
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("at least 2 registered cameras"), std::string::npos) << e.what();
    }
  }
  // A known-cameras file that does not match the photos.
  {
    TempDir other("other");
    fs::create_directories(other / "imgs");
    for (int i = 0; i < 3; ++i) fs::copy_file(scene() / "images" / ("view_00" + std::to_string(i) + ".png"), other / "imgs" / ("photo" + std::to_string(i) + ".png"));
    EXPECT_EQ(runCommand(cliPath() + " import-cameras " + (other / "p").string() + " --images " + (other / "imgs").string() +
                             " --format colmap " + (scene() / "gt").string(), &out), 1);
    EXPECT_NE(out.find("do not match the photos"), std::string::npos) << out;
    EXPECT_NE(out.find((scene() / "gt").string()), std::string::npos) << out;
  }
  // A registered photo that has gone, and a camera turned away (empty depth range): those views
  // are named and skipped, the others still make a cloud.
  {
    TempDir work("gone");
    fs::copy(scene() / "images", work / "imgs");
    fs::copy(scene() / "gt", work / "gt");
    Reconstruction gt = readColmapText(work / "gt");
    Image& away = gt.images.begin()->second;  // view_000 looks the other way
    const Eigen::Vector3d centre = away.center();
    away.q = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())) * away.q;
    away.t = -(away.q * centre);
    writeColmapText(gt, work / "gt");
    Pipeline pipeline;
    Project p = Project::create(work / "p", work / "imgs");
    importKnownCameras(pipeline, p, work / "gt", "colmap", Progress());
    fs::remove(work / "imgs" / "view_005.png");
    const auto r = pipeline.runStage(p, "dense", {{"max_image_size", 320}}, Progress());
    EXPECT_EQ(r.summary["depth_maps"].get<int>(), 10);
    const std::string skipped = r.summary["skipped_views"].dump();
    EXPECT_NE(skipped.find("view_005.png"), std::string::npos) << skipped;
    EXPECT_NE(skipped.find("has gone"), std::string::npos) << skipped;
    EXPECT_NE(skipped.find("view_000.png"), std::string::npos) << skipped;
    EXPECT_NE(skipped.find("depth range"), std::string::npos) << skipped;
    EXPECT_GT(r.summary["points"].get<int>(), 10000);
    // PMVS on the same project: the same views named and left out.
    const auto q = pipeline.runStage(p, "dense", {{"max_image_size", 320}, {"method", "pmvs"}}, Progress());
    EXPECT_LE(q.summary["depth_maps"].get<int>(), 10);
    EXPECT_EQ(q.summary["skipped_views"].dump(), skipped);
    EXPECT_GT(q.summary["points"].get<int>(), 3000);
    // A damaged cluster file whose task says done is reconstructed, not trusted.
    const std::string cloud = readTextFile(p.denseDir() / "fused.ply");
    const fs::path cluster = p.denseDir() / "clusters" / "cluster_000.patch";
    writeTextAtomic(cluster, readTextFile(cluster).substr(0, 2000));
    const auto again = pipeline.runStage(p, "dense", {{"max_image_size", 320}, {"method", "pmvs"}}, Progress(), /*force=*/true);
    EXPECT_EQ(again.summary["depth_maps_reused"].get<int>(), 0);
    EXPECT_TRUE(readTextFile(p.denseDir() / "fused.ply") == cloud);
  }
  // PMVS parameters that cannot work are refused with the reason, before anything is written.
  {
    const fs::path proj = dir_->path() / "badparams";
    knownCamerasProject(scene(), proj);
    EXPECT_EQ(runCommand(cliPath() + " dense " + proj.string() + " --dense.method pmvs --dense.pmvs_window 6", &out), 1);
    EXPECT_NE(out.find("must be odd"), std::string::npos) << out;
    EXPECT_EQ(runCommand(cliPath() + " dense " + proj.string() + " --dense.method pmvs --dense.max_cluster_views 2", &out), 1);
    EXPECT_NE(out.find("at least dense.min_views"), std::string::npos) << out;
    EXPECT_EQ(runCommand(cliPath() + " dense " + proj.string() + " --dense.method voxels", &out), 2);  // a usage error, as for any flag given a wrong value
    EXPECT_NE(out.find("patchmatch"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(proj / "dense" / "fused.ply"));
  }
}

// Issue 35: the sample with clutter beyond the camera ring (boxes and a ball), from its own SfM.
// dense.roi auto keeps the objects: the box (in the truth's frame, through the similarity between
// the camera centres) holds every true object and at most twice their bounding volume, and no
// fused point lies on the clutter, which the run without a region does reconstruct.
TEST(SampleDenseRegion, AutomaticRegionKeepsTheObjectsAndLeavesTheClutterOut) {
  TempDir dir("roi");
  SampleOptions opt;
  opt.views = 12;
  opt.clutter = true;
  writeSyntheticSample(dir / "scene", opt, Progress());
  Project p = runAll(dir / "scene" / "images", dir / "p", {{"dense", {{"max_image_size", 400}}}}, "balanced", "sfm");
  Pipeline pipeline;
  const auto whole = pipeline.runStage(p, "dense", {{"max_image_size", 400}}, Progress());
  const PointCloud all = readCloudPly(p.denseDir() / "fused.ply");
  const auto cropped = pipeline.runStage(p, "dense", {{"max_image_size", 400}, {"roi", "auto"}}, Progress());
  const PointCloud kept = readCloudPly(p.denseDir() / "fused.ply");
  ASSERT_TRUE(cropped.summary["roi"]["used"].get<bool>()) << cropped.summary["roi"].dump();
  const OrientedBox box = OrientedBox::fromJson(readJsonFile(p.denseDir() / "roi.json", "roi"), "roi.json");

  const Reconstruction ours = readColmapText(p.sparseDir()), truth = readColmapText(dir / "scene" / "gt");
  const Similarity sim = similarityToTruth(ours, truth);
  const auto toOurs = [&](const Eigen::Vector3d& t) { return Eigen::Vector3d(sim.R.transpose() * (t - sim.t) / sim.s); };
  // The true objects (boxes, spheres) and the clutter, from the renderer's description.
  const nlohmann::json scene = readJsonFile(dir / "scene" / "gt" / "scene.json", "scene");
  std::vector<Eigen::Vector3d> object_corners, clutter_points;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  const auto corners = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, std::vector<Eigen::Vector3d>* out) {
    for (int k = 0; k < 8; ++k) out->push_back(Eigen::Vector3d(k & 1 ? b.x() : a.x(), k & 2 ? b.y() : a.y(), k & 4 ? b.z() : a.z()));
  };
  const auto vec = [](const nlohmann::json& j) { return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); };
  for (const auto& b : scene["boxes"]) corners(vec(b["min"]), vec(b["max"]), &object_corners);
  for (const auto& s : scene["spheres"]) {
    const Eigen::Vector3d c = vec(s["centre"]), r = Eigen::Vector3d::Constant(s["radius"].get<double>());
    corners(c - r, c + r, &object_corners);
  }
  for (const auto& c : object_corners) lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
  size_t corners_inside = 0;
  for (const auto& c : object_corners) corners_inside += box.contains(toOurs(c));
  const double true_volume = (hi - lo).prod(), box_volume = box.volume() * std::pow(sim.s, 3);
  const auto onClutter = [&](const PointCloud& c) {
    size_t n = 0;
    for (const auto& x : c.xyz) {
      const Eigen::Vector3d t = sim.apply(x.cast<double>());
      bool near = false;
      for (const auto& b : scene["clutter_boxes"]) {
        const Eigen::Vector3d q = (vec(b["min"]) - t).cwiseMax(t - vec(b["max"])).cwiseMax(0.0);
        near = near || q.norm() < 0.1;
      }
      for (const auto& s : scene["clutter_spheres"]) near = near || (t - vec(s["centre"])).norm() < s["radius"].get<double>() + 0.1;
      n += near;
    }
    return n;
  };
  PointCloud sparse_clutter;
  for (const auto& [id, pt] : ours.points) sparse_clutter.xyz.push_back(pt.xyz.cast<float>());
  PointCloud sparse_clutter_in_box;
  for (const auto& x : sparse_clutter.xyz)
    if (box.contains(x.cast<double>())) sparse_clutter_in_box.xyz.push_back(x);
  const size_t clutter_sparse = onClutter(sparse_clutter), clutter_sparse_in_box = onClutter(sparse_clutter_in_box);
  const size_t clutter_all = onClutter(all), clutter_kept = onClutter(kept);
  std::cout << "[ MEASURED ] sparse points on the clutter: " << clutter_sparse << ", inside the box " << clutter_sparse_in_box << "\n";
  EXPECT_GT(clutter_sparse, 100u);
  EXPECT_EQ(clutter_sparse_in_box, 0u);
  std::cout << "[ MEASURED ] region of interest: " << corners_inside << " of " << object_corners.size() << " object corners inside, box "
            << box_volume << " for the objects' " << true_volume << " (" << box_volume / true_volume << "x); points " << all.size()
            << " -> " << kept.size() << ", on the clutter " << clutter_all << " -> " << clutter_kept << "\n";
  EXPECT_GT(clutter_all, 100u);  // the clutter is seen and matched: there is something to leave out
  EXPECT_EQ(clutter_kept, 0u);
  EXPECT_EQ(corners_inside, object_corners.size());
  EXPECT_LT(box_volume, 2.0 * true_volume);
  EXPECT_GT(kept.size(), 0.3 * all.size());
  EXPECT_FALSE(whole.summary["roi"]["used"].get<bool>());
  // The pixels outside the box's silhouette are not matched at all: less work, as much object.
  const double outside = cropped.summary["pixels"]["total"]["outside"].get<double>();
  std::cout << "[ MEASURED ] dense seconds without a region " << whole.summary["seconds"].dump() << ", with " << cropped.summary["seconds"].dump()
            << "; pixels outside the region " << outside << " %\n";
  EXPECT_GT(outside, 20.0);
  EXPECT_EQ(whole.summary["pixels"]["total"]["outside"].get<double>(), 0.0);
  // The mesh of the region's cloud: one piece (the objects standing on the ground inside the box),
  // nothing of the clutter.
  pipeline.runStage(p, "mesh", {}, Progress());
  const TriangleMesh mesh = readMeshPly(p.meshDir() / "mesh.ply");
  std::vector<int> component;
  // Every piece is a true object: its vertices lie on the ground, a box's or a sphere's surface.
  const auto nearTruth = [&](const Eigen::Vector3d& x) {
    const Eigen::Vector3d t = sim.apply(x);
    bool near = std::abs(t.z()) < 0.05;
    for (const auto& b : scene["boxes"]) {
      const Eigen::Vector3d lo = vec(b["min"]), hi = vec(b["max"]);
      const Eigen::Vector3d out = (lo - t).cwiseMax(t - hi);  // > 0 outside along an axis
      near = near || std::abs(out.maxCoeff()) < 0.05;
    }
    for (const auto& q : scene["spheres"]) near = near || std::abs((t - vec(q["centre"])).norm() - q["radius"].get<double>()) < 0.05;
    return near;
  };
  std::vector<size_t> piece_faces(faceComponents(mesh, component), 0), piece_near(piece_faces.size(), 0);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    ++piece_faces[component[f]];
    piece_near[component[f]] += nearTruth(mesh.vertices[mesh.faces[f][0]].cast<double>());
  }
  size_t largest = 0, scraps = 0;
  for (size_t c = 0; c < piece_faces.size(); ++c) {
    largest = std::max(largest, piece_faces[c]);
    const double on_truth = double(piece_near[c]) / piece_faces[c];
    std::cout << "[ MEASURED ] mesh piece " << c << ": " << piece_faces[c] << " faces, " << 100 * on_truth << " % on a true surface\n";
    scraps += on_truth < 0.9;
  }
  PointCloud mesh_vertices;
  mesh_vertices.xyz = mesh.vertices;
  const size_t mesh_on_clutter = onClutter(mesh_vertices);
  std::cout << "[ MEASURED ] mesh of the region: " << mesh.faces.size() << " faces in " << piece_faces.size() << " pieces, the largest "
            << largest << "; vertices on the clutter " << mesh_on_clutter << "\n";
  EXPECT_EQ(scraps, 0u);
  EXPECT_LE(piece_faces.size(), 4u);  // the ground with the boxes, and the spheres (their contact is hidden)
  EXPECT_EQ(mesh_on_clutter, 0u);
  // Boxes that cannot be: a file that is not there, a box of no size; named, and the cloud as it was.
  const auto refused = [&](const std::string& roi) {
    try {
      pipeline.runStage(p, "dense", {{"max_image_size", 400}, {"roi", roi}}, Progress());
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const fs::path flat = dir / "flat_box.json";
  writeTextAtomic(flat, R"({"centre": [0, 0, 0], "size": [0, 1, 1]})");
  EXPECT_NE(refused((dir / "no_such_box.json").string()).find("no_such_box.json"), std::string::npos);
  EXPECT_NE(refused(flat.string()).find("positive"), std::string::npos) << refused(flat.string());
  const fs::path away = dir / "away_box.json";
  OrientedBox far_box = box;
  far_box.centre += 1000.0 * box.size.norm() * Eigen::Vector3d::UnitX();
  writeTextAtomic(away, far_box.toJson().dump());
  EXPECT_NE(refused(away.string()).find("no photo sees"), std::string::npos) << refused(away.string());
  EXPECT_EQ(readCloudPly(p.denseDir() / "fused.ply").size(), kept.size());
  // A box set by hand from the command line (half the automatic one, upright in the model's
  // frame): shown back, and the next dense run keeps only what lies in it.
  std::string out;
  const std::string set = " roi " + p.dir().string() + " --set " + std::to_string(box.centre.x()) + " " + std::to_string(box.centre.y()) +
                          " " + std::to_string(box.centre.z()) + " " + std::to_string(0.5 * box.size.x()) + " " +
                          std::to_string(0.5 * box.size.y()) + " " + std::to_string(0.5 * box.size.z());
  ASSERT_EQ(runCommand(cliPath() + set, &out), 0) << out;
  ASSERT_EQ(runCommand(cliPath() + " roi " + p.dir().string() + " --show", &out), 0) << out;
  EXPECT_NE(out.find("set by hand"), std::string::npos) << out;
  EXPECT_EQ(runCommand(cliPath() + " roi " + p.dir().string() + " --set 0 0 0 1 1 -1", &out), 1);
  EXPECT_NE(out.find("positive"), std::string::npos) << out;
  ASSERT_EQ(runCommand(cliPath() + " dense " + p.dir().string() + " --dense.max_image_size 400", &out), 0) << out;
  const OrientedBox hand = OrientedBox::fromJson(readJsonFile(p.dir() / "roi.json", "roi"), "roi.json");
  const PointCloud in_hand_box = readCloudPly(p.denseDir() / "fused.ply");
  size_t outside_hand_box = 0;
  for (const auto& x : in_hand_box.xyz) outside_hand_box += !hand.contains(x.cast<double>());
  std::cout << "[ MEASURED ] box set by hand: " << in_hand_box.size() << " points (automatic box " << kept.size() << "), "
            << outside_hand_box << " outside it\n";
  EXPECT_EQ(outside_hand_box, 0u);
  EXPECT_LT(in_hand_box.size(), kept.size());
  EXPECT_GT(in_hand_box.size(), 1000u);
}

namespace {

// Masks for the sample's photos that black out every ray meeting a sphere (from the true cameras),
// named photo.png.png (COLMAP's way) for the even views and photo.png for the odd ones.
void writeSphereMasks(const fs::path& scene, const Eigen::Vector3d& centre, double radius, const fs::path& out) {
  fs::create_directories(out);
  const Reconstruction truth = readColmapText(scene / "gt");
  int k = 0;
  for (const auto& [id, img] : truth.images) {
    const Camera& cam = truth.cameras.at(img.camera_id);
    cv::Mat mask(cam.height, cam.width, CV_8U, cv::Scalar(255));
    const Eigen::Vector3d c = img.center();
    const Eigen::Matrix3d Rt = img.R().transpose();
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const Eigen::Vector2d n = cam.unproject(Eigen::Vector2d(x, y));
        const Eigen::Vector3d d = (Rt * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
        const Eigen::Vector3d oc = c - centre;
        const double b = oc.dot(d), disc = b * b - (oc.squaredNorm() - radius * radius);
        if (disc >= 0 && -b + std::sqrt(disc) > 0) mask.at<uint8_t>(y, x) = 0;
      }
    const std::string name = k++ % 2 == 0 ? img.name + ".png" : fs::path(img.name).replace_extension(".png").string();
    cv::imwrite((out / name).string(), mask);
  }
}

}  // namespace

// Issue 35: masks that cut one object (the small sphere) out of every photo: the dense cloud and
// the mesh have nothing on it, while the other sphere, unmasked, is there as before. Masks that
// cannot be used are named and their photos used whole.
TEST(SampleMasks, AMaskedObjectIsLeftOut) {
  TempDir dir("masks");
  SampleOptions opt;
  opt.views = 12;
  writeSyntheticSample(dir / "scene", opt, Progress());
  const nlohmann::json scene = readJsonFile(dir / "scene" / "gt" / "scene.json", "scene");
  const auto vec = [](const nlohmann::json& j) { return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); };
  const Eigen::Vector3d masked_centre = vec(scene["spheres"][1]["centre"]), kept_centre = vec(scene["spheres"][0]["centre"]);
  const double masked_r = scene["spheres"][1]["radius"].get<double>(), kept_r = scene["spheres"][0]["radius"].get<double>();
  writeSphereMasks(dir / "scene", masked_centre, masked_r, dir / "masks");
  Project p = runAll(dir / "scene" / "images", dir / "p", {{"import", {{"masks", (dir / "masks").string()}}}, {"dense", {{"max_image_size", 400}}}},
                     "balanced", "mesh");
  EXPECT_EQ(p.stage("import").summary["masks"]["found"].get<int>(), 12);
  const Similarity sim = similarityToTruth(readColmapText(p.sparseDir()), readColmapText(dir / "scene" / "gt"));
  // On a sphere's surface (within 0.01, about 7 times the sample's median dense error from its own
  // SfM; points hovering farther off, where rays graze the masked outline, are not the object) and
  // off the ground (where the sphere stands, the ground meets it).
  const auto onSphere = [&](const std::vector<Eigen::Vector3f>& xyz, const Eigen::Vector3d& c, double r) {
    size_t n = 0;
    for (const auto& x : xyz) {
      const Eigen::Vector3d t = sim.apply(x.cast<double>());
      n += std::abs((t - c).norm() - r) < 0.01 && t.z() > 0.08;
    }
    return n;
  };
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  const TriangleMesh mesh = readMeshPly(p.meshDir() / "mesh.ply");
  std::vector<Eigen::Vector3f> sparse;
  for (const auto& [id, pt] : readColmapText(p.sparseDir()).points) sparse.push_back(pt.xyz.cast<float>());
  const size_t sparse_masked = onSphere(sparse, masked_centre, masked_r), sparse_kept = onSphere(sparse, kept_centre, kept_r);
  std::cout << "[ MEASURED ] sparse points on the masked sphere " << sparse_masked << ", on the other " << sparse_kept << "\n";
  EXPECT_EQ(sparse_masked, 0u);  // its features were dropped
  EXPECT_GT(sparse_kept, 50u);
  const size_t cloud_masked = onSphere(cloud.xyz, masked_centre, masked_r), cloud_kept = onSphere(cloud.xyz, kept_centre, kept_r);
  const size_t mesh_masked = onSphere(mesh.vertices, masked_centre, masked_r), mesh_kept = onSphere(mesh.vertices, kept_centre, kept_r);
  std::cout << "[ MEASURED ] masked sphere: " << cloud_masked << " dense points, " << mesh_masked << " mesh vertices; the other sphere "
            << cloud_kept << " and " << mesh_kept << "; " << p.stage("dense").summary["pixels"]["total"].dump() << "\n";
  EXPECT_EQ(cloud_masked, 0u);
  EXPECT_EQ(mesh_masked, 0u);
  EXPECT_GT(cloud_kept, 1000u);
  EXPECT_GT(mesh_kept, 1000u);
  // PMVS on the same project: its patches where the masks leave them out are dropped.
  Pipeline pipeline;
  pipeline.runStage(p, "dense", {{"max_image_size", 400}, {"method", "pmvs"}}, Progress());
  const PointCloud patches = readCloudPly(p.denseDir() / "fused.ply");
  const size_t pmvs_masked = onSphere(patches.xyz, masked_centre, masked_r), pmvs_kept = onSphere(patches.xyz, kept_centre, kept_r);
  std::cout << "[ MEASURED ] PMVS: masked sphere " << pmvs_masked << " patches, the other " << pmvs_kept << "\n";
  EXPECT_EQ(pmvs_masked, 0u);
  EXPECT_GT(pmvs_kept, 300u);
  // A mask folder with a mask missing, one of the wrong size and one in shades of grey: named,
  // the photos used whole (the grey one split at the middle).
  const fs::path bad = dir / "bad_masks";
  fs::copy(dir / "masks", bad);
  fs::remove(bad / "view_000.png.png");
  cv::imwrite((bad / "view_002.png.png").string(), cv::Mat(10, 10, CV_8U, cv::Scalar(255)));
  cv::Mat grey(opt.height, opt.width, CV_8U, cv::Scalar(128));
  cv::imwrite((bad / "view_004.png.png").string(), grey);
  std::string out;
  const fs::path other = dir / "other";
  EXPECT_EQ(runCommand(cliPath() + " run --project " + other.string() + " --images " + (dir / "scene" / "images").string() +
                           " --until import --import.masks " + bad.string(), &out), 0) << out;
  EXPECT_NE(out.find("view_002.png.png"), std::string::npos) << out;
  EXPECT_NE(out.find("the photo's size"), std::string::npos) << out;
  EXPECT_NE(out.find("grey"), std::string::npos) << out;
  EXPECT_NE(out.find("view_000.png"), std::string::npos) << out;
  Project reopened = Project::open(other);
  EXPECT_EQ(reopened.stage("import").summary["masks"]["found"].get<int>(), 10);
  // A folder that is not there stops the import with its name, the project as it was.
  EXPECT_EQ(runCommand(cliPath() + " run --project " + other.string() + " --until import --import.masks " + (dir / "nowhere").string(), &out), 1);
  EXPECT_NE(out.find("nowhere"), std::string::npos) << out;
  Project after = Project::open(other);
  EXPECT_EQ(after.stage("import").summary["masks"]["found"].get<int>(), 10);
}

// Issue 35: masks made from the region of interest. The sparse-texture sample stands on a black
// cloth before a black backdrop (a plain background, as on a turntable); with dense.cut_background
// each photo is cut to the objects inside the box's outline.
TEST(SampleDenseRegion, APlainBackgroundIsCutAway) {
  TempDir dir("cut");
  SampleOptions opt;
  opt.views = 12, opt.width = 400, opt.height = 300, opt.scene = SampleScene::SparseTexture;
  opt.focal = 620.0 * opt.width / 640.0;  // the field of view of `parallax-cli sample`: the objects in the middle
  writeSyntheticSample(dir / "scene", opt, Progress());
  Project p = knownCamerasProject(dir / "scene", dir / "p");
  // A box around the true objects, padded by 0.15 (as a region of interest would be).
  const nlohmann::json scene = readJsonFile(dir / "scene" / "gt" / "scene.json", "scene");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& b : scene["boxes"])
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], b["min"][k].get<double>()), hi[k] = std::max(hi[k], b["max"][k].get<double>());
  for (const auto& s : scene["spheres"])
    for (int k = 0; k < 3; ++k) {
      const double c = s["centre"][k].get<double>(), r = s["radius"].get<double>();
      lo[k] = std::min(lo[k], c - r), hi[k] = std::max(hi[k], c + r);
    }
  OrientedBox box;
  box.centre = 0.5 * (lo + hi);
  box.size = (hi - lo).array() + 0.3;
  writeTextAtomic(dir / "box.json", box.toJson().dump());
  Pipeline pipeline;
  struct Run {
    size_t points = 0;
    double object_kept = 0, background_share = 0;  // over all views
  };
  const auto run = [&](bool cut) {
    pipeline.runStage(p, "dense", {{"roi", (dir / "box.json").string()}, {"cut_background", cut}}, Progress());
    Run r;
    r.points = readCloudPly(p.denseDir() / "fused.ply").size();
    double object = 0, object_kept = 0, kept = 0, background_kept = 0;
    for (const auto& e : fs::directory_iterator(dir / "scene" / "images")) {
      const cv::Mat photo = readImage(e.path(), ImageMode::Colour);
      const cv::Mat mask = readViewMask(p.denseDir(), e.path().filename().string());
      if (mask.empty() || mask.size() != photo.size()) continue;
      cv::Mat channels[3];
      cv::split(photo, channels);
      const cv::Mat truth = cv::max(channels[0], cv::max(channels[1], channels[2])) > 12;  // black: the cloth and backdrop
      object += cv::countNonZero(truth), object_kept += cv::countNonZero(truth & mask);
      kept += cv::countNonZero(mask), background_kept += cv::countNonZero(mask & ~truth);
    }
    r.object_kept = object_kept / std::max(1.0, object);
    r.background_share = background_kept / std::max(1.0, kept);
    return r;
  };
  const Run outline = run(false), cut = run(true);
  std::cout << "[ MEASURED ] plain background: the box's outline keeps " << 100 * outline.object_kept << " % of the object's pixels, "
            << 100 * outline.background_share << " % of what it keeps is background; cut: " << 100 * cut.object_kept << " %, "
            << 100 * cut.background_share << " %; dense points " << outline.points << " -> " << cut.points << "; "
            << p.stage("dense").summary["pixels"]["total"].dump() << "\n";
  EXPECT_GT(outline.object_kept, 0.999);
  EXPECT_GT(outline.background_share, 0.4);
  EXPECT_GT(cut.object_kept, 0.99);
  EXPECT_LT(cut.background_share, 0.2);
  EXPECT_GT(cut.points, 0.95 * outline.points);
}
