// The built-in synthetic sample: rendered here with known cameras, reconstructed, compared.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "base/atomic_file.h"
#include "base/error.h"
#include "eval/pose_eval.h"
#include "eval/synthetic_scene.h"
#include "geometry/pose_estimation.h"
#include "geometry/upright.h"
#include "io/model_io.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

class SampleSfm : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("sample");
    SampleOptions opt;
    writeSyntheticSample(dir_->path() / "scene", opt, Progress());
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
};
TempDir* SampleSfm::dir_ = nullptr;

TEST_F(SampleSfm, AllViewsRegisteredWithTightErrors) {
  const fs::path proj = dir_->path() / "project";
  Project p = runAll(dir_->path() / "scene" / "images", proj);
  const auto& s = p.stages.at("sfm").summary;
  EXPECT_EQ(s["registered"].get<int>(), 24);
  EXPECT_EQ(s["models"].get<int>(), 1);
  EXPECT_GT(s["points"].get<int>(), 3000);
  EXPECT_LT(s["mean_reprojection_error_px"].get<double>(), 0.5);
  // Against the renderer's own cameras: the truth is exact, so the bounds are tight.
  const Reconstruction rec = readColmapText(proj / "sparse");
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(dir_->path() / "scene" / "gt", "colmap"));
  EXPECT_EQ(ev.registered, 24);
  EXPECT_LT(ev.rotation_mean_deg, 0.1);
  EXPECT_LT(ev.rotation_max_deg, 0.2);
  EXPECT_LT(ev.centre_rms_percent, 0.1);
  // The focal length was not in EXIF (PNG): self-calibration + BA must find the renderer's 620 px.
  EXPECT_NEAR(rec.cameras.begin()->second.focalX(), 620.0, 3.0);
  for (const char* f : {"cameras.txt", "images.txt", "points3D.txt", "sparse.ply", "bundle.out", "list.txt", "model.nvm", "summary.json"})
    EXPECT_TRUE(fs::exists(proj / "sparse" / f)) << f;
  // Re-running with nothing changed skips every stage.
  Pipeline pipeline;
  for (const auto& name : {"import", "features", "match", "sfm"}) EXPECT_TRUE(pipeline.runStage(p, name, {}, Progress()).skipped) << name;
  // Forced again with the same seed: the very same model.
  const std::string first = readTextFile(proj / "sparse" / "images.txt");
  pipeline.runStage(p, "sfm", {}, Progress(), /*force=*/true);
  EXPECT_EQ(readTextFile(proj / "sparse" / "images.txt"), first);
}

// Issue 35: which way is up, from the sample's own structure from motion with a random rotation
// applied to its frame: the truth's up (+Z, the ground disc's normal) carried into the model's frame
// by the similarity between its camera centres and the renderer's, against what the cameras' level
// rows and the floor (the sparse points on the ground) say.
TEST_F(SampleSfm, UpIsFoundFromTheCamerasAndTheFloor) {
  const fs::path proj = dir_->path() / "upright";
  runAll(dir_->path() / "scene" / "images", proj);
  const Reconstruction rec = readColmapText(proj / "sparse");
  const Reconstruction truth = readColmapText(dir_->path() / "scene" / "gt");
  const Similarity sim = similarityToTruth(rec, truth);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -0.8, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d true_up = turn * sim.R.transpose() * Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Matrix3d> cams;
  for (const auto& [id, img] : rec.images)
    if (img.registered) cams.push_back(img.R() * turn.transpose());
  std::vector<Eigen::Vector3d> points;
  for (const auto& [id, pt] : rec.points) points.push_back(turn * pt.xyz);
  const UprightEstimate up = estimateUpright(cams, points);
  const auto deg = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180 / M_PI; };
  std::cout << "[ MEASURED ] sample's up: " << up.method << " " << deg(up.up, true_up) << " deg from the truth (cameras alone "
            << deg(up.cameras_up, true_up) << " deg; floor " << up.floor_points << " of " << points.size() << " points)\n";
  ASSERT_TRUE(up.found);
  EXPECT_EQ(up.method, "floor");
  EXPECT_LT(deg(up.up, true_up), 2.0);
  EXPECT_LT(deg(up.cameras_up, true_up), 5.0);
  EXPECT_LT(deg(up.rotation * true_up, Eigen::Vector3d::UnitZ()), 2.0);
}

// The global mapper (rotation averaging, positions from points, one adjustment) on the same photos:
// every view, as tight as the incremental mapper (measured 0.032 deg, 0.023 %).
TEST_F(SampleSfm, GlobalMapperRegistersAllWithTightErrors) {
  const fs::path proj = dir_->path() / "global";
  Project p = runAll(dir_->path() / "scene" / "images", proj, {{"sfm", {{"mapper", "global"}}}});
  const auto& s = p.stages.at("sfm").summary;
  EXPECT_EQ(s["mapper"].get<std::string>(), "global");
  EXPECT_EQ(s["registered"].get<int>(), 24);
  const Reconstruction rec = readColmapText(proj / "sparse");
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(dir_->path() / "scene" / "gt", "colmap"));
  EXPECT_EQ(ev.registered, 24);
  EXPECT_LT(ev.rotation_mean_deg, 0.1);
  EXPECT_LT(ev.centre_rms_percent, 0.1);
  EXPECT_NEAR(rec.cameras.begin()->second.focalX(), 620.0, 3.0);
}

// A camera per photo (import.camera_mode = per-image), as for a zoom lens: 24 focal lengths to find
// instead of one. Self-calibration pools the photos of one size for the start; every view must still
// register and each focal length land near the renderer's 620 px.
TEST_F(SampleSfm, CameraPerImageFindsEveryFocalLength) {
  const fs::path proj = dir_->path() / "per_image";
  Project p = runAll(dir_->path() / "scene" / "images", proj, {{"import", {{"camera_mode", "per-image"}}}});
  EXPECT_EQ(p.stages.at("import").summary["cameras"].get<int>(), 24);
  EXPECT_EQ(p.stages.at("sfm").summary["registered"].get<int>(), 24);
  const Reconstruction rec = readColmapText(proj / "sparse");
  ASSERT_EQ(rec.cameras.size(), 24u);
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(dir_->path() / "scene" / "gt", "colmap"));
  EXPECT_EQ(ev.registered, 24);
  EXPECT_LT(ev.rotation_mean_deg, 0.1);
  EXPECT_LT(ev.centre_rms_percent, 0.1);
  double worst = 0;
  for (const auto& [id, c] : rec.cameras) worst = std::max(worst, std::abs(c.focalX() - 620.0));
  EXPECT_LT(worst, 4.0) << "largest focal length error, px";
  // measured 0.032 deg, 0.043 %, 0.86 px
  std::printf("per-image cameras: rotation %.3f deg, centres %.3f %%, largest focal error %.2f px\n", ev.rotation_mean_deg,
              ev.centre_rms_percent, worst);
}

// Photos in two folders from two cameras (two phones, or a zoom at two settings), different focal
// lengths and viewpoints: import.camera_mode per-folder gives each folder its camera, reads the
// subfolders, and self-calibration finds both focal lengths.
TEST(SampleSfmFolders, CameraPerFolderFindsBothFocalLengths) {
  TempDir dir("folders");
  SampleOptions wide, tele;
  wide.views = tele.views = 12;
  tele.focal = 820, tele.radius = 3.6, tele.height_z = 1.0;
  writeSyntheticSample(dir.path() / "wide", wide, Progress());
  writeSyntheticSample(dir.path() / "tele", tele, Progress());
  // One folder per camera; the tele photos renamed so that the two truths merge by file name.
  const fs::path photos = dir.path() / "photos";
  GroundTruth truth = readGroundTruth(dir.path() / "wide" / "gt", "colmap");
  std::map<std::string, double> true_focal;
  for (const char* which : {"wide", "tele"}) {
    fs::create_directories(photos / which);
    for (const auto& e : fs::directory_iterator(dir.path() / which / "images")) {
      const std::string name = std::string(which) == "tele" ? "t_" + e.path().filename().string() : e.path().filename().string();
      fs::rename(e.path(), photos / which / name);
      true_focal[std::string(which) + "/" + name] = std::string(which) == "tele" ? tele.focal : wide.focal;
    }
  }
  for (const auto& [name, pose] : readGroundTruth(dir.path() / "tele" / "gt", "colmap")) truth["t_" + name] = pose;
  ASSERT_EQ(truth.size(), 24u);
  const fs::path proj = dir.path() / "project";
  Project p = runAll(photos, proj, {{"import", {{"camera_mode", "per-folder"}}}});
  EXPECT_EQ(p.stages.at("import").summary["cameras"].get<int>(), 2);
  EXPECT_EQ(p.stages.at("sfm").summary["registered"].get<int>(), 24);
  const Reconstruction rec = readColmapText(proj / "sparse");
  ASSERT_EQ(rec.cameras.size(), 2u);
  const PoseEvaluation ev = evaluatePoses(rec, truth);
  EXPECT_EQ(ev.registered, 24);
  EXPECT_LT(ev.rotation_mean_deg, 0.1);
  EXPECT_LT(ev.centre_rms_percent, 0.1);
  double worst = 0;
  for (const auto& [id, img] : rec.images) {
    ASSERT_TRUE(true_focal.count(img.name)) << img.name;
    worst = std::max(worst, std::abs(rec.cameras.at(img.camera_id).focalX() - true_focal.at(img.name)) / true_focal.at(img.name));
  }
  EXPECT_LT(worst, 0.01) << "largest relative focal length error";
  std::printf("per-folder cameras: rotation %.3f deg, centres %.3f %%, largest focal error %.3f %%\n", ev.rotation_mean_deg,
              ev.centre_rms_percent, 100 * worst);
}

TEST_F(SampleSfm, CancelledStageLeavesProjectAsItWas) {
  const fs::path proj = dir_->path() / "cancel";
  Project p = runAll(dir_->path() / "scene" / "images", proj, {{"features", {{"max_features", 3000}}}});
  const std::string json_before = readTextFile(proj / "project.json");
  const std::string images_before = readTextFile(proj / "sparse" / "images.txt");
  const auto db_size = fs::file_size(proj / "database.db");
  Pipeline pipeline;
  for (const std::string stage : {"features", "match", "sfm"}) {
    CancelToken token;
    int reports = 0;
    Progress progress([&](double, const std::string&) { if (++reports == 3) token.cancel(); }, token);
    EXPECT_THROW(pipeline.runStage(p, stage, nlohmann::json::object(), progress, /*force=*/true), Cancelled) << stage;
    EXPECT_EQ(readTextFile(proj / "project.json"), json_before) << stage;
    EXPECT_EQ(readTextFile(proj / "sparse" / "images.txt"), images_before) << stage;
    EXPECT_EQ(fs::file_size(proj / "database.db"), db_size) << stage;
  }
  // Nothing half-written is left behind.
  for (const auto& e : fs::directory_iterator(proj))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  // The project still works: everything is up to date.
  EXPECT_TRUE(pipeline.upToDate(p, "sfm"));
}

TEST_F(SampleSfm, ChangedParameterReRunsOnlyFromThatStage) {
  const fs::path proj = dir_->path() / "rerun";
  Project p = runAll(dir_->path() / "scene" / "images", proj, {{"features", {{"max_features", 2000}}}});
  Pipeline pipeline;
  EXPECT_TRUE(pipeline.runStage(p, "import", {}, Progress()).skipped);
  EXPECT_TRUE(pipeline.runStage(p, "features", {}, Progress()).skipped);
  EXPECT_FALSE(pipeline.runStage(p, "match", {{"ratio", 0.75}}, Progress()).skipped);
  EXPECT_FALSE(pipeline.upToDate(p, "sfm"));
  EXPECT_EQ(Project::open(proj).stages.at("match").params["ratio"].get<double>(), 0.75);
}

// Issue 33: narrow lenses without EXIF. A 16-view ring with a 10 and a 6 degree field of view (focal
// length 5.7 and 9.5 image widths), the texture-poor scene on black: self-calibration cannot pin
// the focal length down (a ring round one point), so the focal-length search runs although every
// photo registers. Without it, the 6 degree ring at 720 x 540 registered 16/16 at 0.24 px in a
// wrong shape (focal 1.9 times the truth, cameras 105 degrees off; at 800 x 600: +9.6 %, 32 deg),
// and at 640 x 480 missed the focal length by 3.5 %. Measured with it: 640: 10 deg -0.86 %, 0.080
// deg; 6 deg -0.75 %, 0.057 deg; 720: 6 deg +1.2 %, 0.11 deg (600 to 960 px by the CLI: within 0.8 %).
namespace {
void narrowLensRing(double fov, int width, int height, const nlohmann::json& sfm = nlohmann::json::object()) {
  TempDir dir("narrow");
  SampleOptions opt;
  opt.views = 16;
  opt.fov_deg = fov;
  opt.width = width;
  opt.height = height;
  opt.scene = SampleScene::SparseTexture;
  writeSyntheticSample(dir / "scene", opt, Progress());
  Project p = runAll(dir / "scene" / "images", dir / "p", {{"sfm", sfm}});
  const Reconstruction rec = readColmapText(dir / "p" / "sparse");
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(dir / "scene" / "gt", "colmap"));
  const double truth = sampleFocal(opt), found = rec.cameras.begin()->second.focalX();
  std::cout << "[ MEASURED ] narrow lens " << fov << " deg at " << width << " px" << (sfm.empty() ? "" : " with sfm " + sfm.dump()) << ": " << ev.registered << " / 16, focal " << found
            << " px for " << truth << ", rotation " << ev.rotation_mean_deg << " deg, features a photo "
            << p.stages.at("features").summary["features_per_image"] << "\n";
  EXPECT_TRUE(p.stages.at("sfm").summary["focal_search"]["searched"].get<bool>());
  EXPECT_GE(ev.registered, 15);
  EXPECT_NEAR(found, truth, 0.02 * truth);
  EXPECT_LT(ev.rotation_mean_deg, 0.3);
}
}  // namespace

TEST(SampleNarrowLens, TenDegreesOnBlack) { narrowLensRing(10.0, 640, 480); }
TEST(SampleNarrowLens, SixDegreesOnBlack) { narrowLensRing(6.0, 640, 480); }
TEST(SampleNarrowLens, SixDegreesOnBlackAtAnotherSize) { narrowLensRing(6.0, 720, 540); }
// Without self-calibration every camera counts as unpinned: the narrow lens is searched all the same.
TEST(SampleNarrowLens, SixDegreesOnBlackWithoutSelfCalibration) { narrowLensRing(6.0, 640, 480, {{"self_calibrate", false}}); }
