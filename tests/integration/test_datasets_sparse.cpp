// Sparse reconstruction on the real data sets, against their ground truth (issue 2's acceptance).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <iostream>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/pose_eval.h"
#include "io/database.h"
#include "io/known_cameras.h"
#include "io/model_io.h"
#include "pipeline/known_cameras_project.h"
#include "scene/model_upright.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {
struct Result {
  nlohmann::json summary;
  Reconstruction rec;
};

Result reconstruct(const fs::path& images, const std::string& tag) {
  TempDir dir(tag);
  Project p = runAll(images, dir / "p");
  Result r{p.stages.at("sfm").summary, readColmapText(dir / "p" / "sparse")};
  double total = 0;
  for (const auto& [name, s] : p.stages) total += s.seconds;
  std::cout << "[ MEASURED ] " << tag << ": registered " << r.summary["registered"] << "/" << r.summary["images"]
            << ", points " << r.summary["points"] << ", track " << r.summary["mean_track_length"] << ", reproj "
            << r.summary["mean_reprojection_error_px"] << " px, total " << total << " s\n";
  return r;
}

// Each point's colour against the mean of its observations' pixels, found here again with OpenCV's
// decoder (bilinear, as the pipeline samples): the points whose colour is off by more than one level.
int pointsWithWrongColour(const Reconstruction& rec, const fs::path& image_dir) {
  std::map<int, cv::Mat> photos;
  for (const auto& [id, img] : rec.images)
    if (img.registered) photos[id] = cv::imread((image_dir / img.name).string(), cv::IMREAD_COLOR);
  int wrong = 0;
  for (const auto& [pid, p] : rec.points) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& el : p.track) {
      const cv::Mat& m = photos.at(el.image_id);
      const Eigen::Vector2d& x = rec.images.at(el.image_id).points2d[el.point2d_idx];
      const int x0 = static_cast<int>(std::floor(x.x())), y0 = static_cast<int>(std::floor(x.y()));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) continue;
      const double fx = x.x() - x0, fy = x.y() - y0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const cv::Vec3b v = m.at<cv::Vec3b>(y0 + dy, x0 + dx);
          sum += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * Eigen::Vector3d(v[2], v[1], v[0]);
        }
      ++n;
    }
    if (n == 0) continue;
    for (int c = 0; c < 3; ++c)
      if (std::abs(sum[c] / n - p.color[c]) > 1.0) {
        ++wrong;
        break;
      }
  }
  return wrong;
}

void report(const std::string& tag, const PoseEvaluation& ev) {
  std::cout << "[ MEASURED ] " << tag << ": rotation mean " << ev.rotation_mean_deg << " deg, max " << ev.rotation_max_deg
            << " deg, centre RMS " << ev.centre_rms << " (" << ev.centre_rms_percent << " % of extent)\n";
}

// The temple from its photos with some parameters changed: all 16 photos registered, and the
// cameras against the ground truth.
struct TempleRun {
  Project project;
  PoseEvaluation ev;
};
TempleRun reconstructTemple(const fs::path& d, const fs::path& project_dir, const nlohmann::json& overrides, const std::string& tag) {
  TempleRun r{runAll(d, project_dir, overrides), {}};
  EXPECT_EQ(r.project.stages.at("sfm").summary["registered"].get<int>(), 16) << tag;
  r.ev = evaluatePoses(readColmapText(project_dir / "sparse"), readGroundTruth(d / "templeSR_par.txt", "middlebury"));
  report(tag, r.ev);
  EXPECT_EQ(r.ev.registered, 16) << tag;
  return r;
}

UprightEstimate uprightOf(const Reconstruction& rec, std::vector<Eigen::Vector3d>* points) {
  for (const auto& [id, p] : rec.points) points->push_back(p.xyz);
  return uprightOfModel(rec);
}

// The points a photo sees inside a pixel rectangle [x0, x1) x [y0, y1).
std::vector<Eigen::Vector3d> pointsSeenIn(const Reconstruction& rec, const std::string& photo, double x0, double y0, double x1,
                                          double y1) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& [id, img] : rec.images) {
    if (img.name != photo) continue;
    for (size_t k = 0; k < img.points2d.size(); ++k) {
      const Eigen::Vector2d& x = img.points2d[k];
      if (img.point3d_ids[k] >= 0 && x.x() >= x0 && x.x() < x1 && x.y() >= y0 && x.y() < y1)
        out.push_back(rec.points.at(img.point3d_ids[k]).xyz);
    }
  }
  return out;
}

// The least-squares plane's normal; *flatness: its smallest spread over the middle one (0 = flat).
Eigen::Vector3d planeNormal(const std::vector<Eigen::Vector3d>& pts, double* flatness) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= double(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  *flatness = std::sqrt(eig.eigenvalues()(0) / std::max(1e-300, eig.eigenvalues()(1)));
  return eig.eigenvectors().col(0);
}

// The normal of the plane most points lie on (RANSAC, tolerance 1 % of the points' spread).
Eigen::Vector3d dominantPlaneNormal(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= double(pts.size());
  double spread = 0;
  for (const auto& p : pts) spread += (p - mean).norm();
  const double tol = 0.01 * spread / double(pts.size());
  std::mt19937 rng(11);
  std::uniform_int_distribution<size_t> pick(0, pts.size() - 1);
  Eigen::Vector3d best = Eigen::Vector3d::UnitZ();
  size_t most = 0;
  for (int t = 0; t < 2000; ++t) {
    const Eigen::Vector3d &a = pts[pick(rng)], &b = pts[pick(rng)], &c = pts[pick(rng)];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    size_t in = 0;
    for (const auto& p : pts) in += std::abs(n.normalized().dot(p - a)) < tol;
    if (in > most) most = in, best = n.normalized();
  }
  return best;
}

double degreesBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}
}  // namespace

TEST(DatasetSparse, MiddleburyTempleSparseRing) {
  PARALLAX_REQUIRE_DATASET(d, "middlebury_temple_sparse_ring");
  const Result r = reconstruct(d, "temple");
  EXPECT_EQ(r.summary["registered"].get<int>(), 16);
  EXPECT_EQ(r.summary["models"].get<int>(), 1);
  const PoseEvaluation ev = evaluatePoses(r.rec, readGroundTruth(d / "templeSR_par.txt", "middlebury"));
  report("temple", ev);
  EXPECT_EQ(pointsWithWrongColour(r.rec, d), 0) << "of " << r.rec.points.size() << " points";
  EXPECT_EQ(ev.registered, 16);
  EXPECT_LE(ev.rotation_mean_deg, 0.3);
  EXPECT_LE(ev.centre_rms_percent, 0.3);
}

// Issue 33: the temple with its grey levels x 0.25 (rounded to 8 bits). Without a focal length the
// ring breaks at its weak link (photos 3, 4 and 14 hang on the rest by a few dozen matches): three
// models of 6, 7 and 3 photos. The largest then tries the photos the others took and registers all
// 16 (before: 7 of 16, 13 after the focal-length search). Measured 0.244 deg, 0.29 % against 0.181
// deg for the photos as they are; told its lens, the dark temple gives 0.227 deg.
TEST(DatasetSparse, MiddleburyTempleDarkened) {
  PARALLAX_REQUIRE_DATASET(d, "middlebury_temple_sparse_ring");
  TempDir dir("temple_dark");
  spoilPhotos(d, dir / "photos", 0.25, 0.0);
  TempleRun guessed = reconstructTemple(dir / "photos", dir / "guessed", {}, "dark temple, focal length guessed");
  EXPECT_EQ(guessed.project.stages.at("sfm").summary["models"].get<int>(), 1);
  EXPECT_LE(guessed.ev.rotation_mean_deg, 0.3);
  EXPECT_LE(guessed.ev.centre_rms_percent, 0.4);
  TempleRun told = reconstructTemple(dir / "photos", dir / "told", {{"import", {{"focal_px", 1520}}}}, "dark temple, focal length given");
  EXPECT_LE(told.ev.rotation_mean_deg, 0.3);
  EXPECT_LE(told.ev.centre_rms_percent, 0.35);
  EXPECT_FALSE(told.project.stages.at("sfm").summary["focal_search"]["searched"].get<bool>());
}

// The global mapper: the focal length from fundamental matrices is not determined here (a ring
// around the temple: its minimum, 343 px for about 1520, is refused as not distinct), so it starts
// from the guess and the relative poses are redone from the adjusted focal length until it settles.
// Measured 0.22 deg, 0.33 % (the incremental mapper: 0.18 deg, 0.19 %).
TEST(DatasetSparse, MiddleburyTempleGlobalMapper) {
  PARALLAX_REQUIRE_DATASET(d, "middlebury_temple_sparse_ring");
  TempDir dir("temple_global");
  auto [p, ev] = reconstructTemple(d, dir / "p", {{"sfm", {{"mapper", "global"}}}}, "temple, global mapper");
  EXPECT_LE(ev.rotation_mean_deg, 1.0);   // measured 0.49 deg
  EXPECT_LE(ev.centre_rms_percent, 0.7);  // measured 0.35 %
  EXPECT_EQ(pointsWithWrongColour(readColmapText(dir / "p" / "sparse"), d), 0);

  // A database without the features stage's keypoint colours (COLMAP's own, or an older
  // Parallax's): the photos are read again for them, and the colours are as right.
  {
    Database db(p.databasePath());
    db.clearKeypointColours();
  }
  Pipeline().runStage(p, "sfm", {}, Progress(), /*force=*/true);
  const Reconstruction again = readColmapText(dir / "p" / "sparse");
  EXPECT_GT(again.points.size(), 1000u);
  EXPECT_EQ(pointsWithWrongColour(again, d), 0) << "of " << again.points.size() << " points";
}

// Matching by FLANN's kd-trees instead of the exact search (what `auto` takes for photos with very
// many features on processors without VNNI): the same registration and accuracy, and nearly the
// exact search's verified matches.
TEST(DatasetSparse, MiddleburyTempleWithApproximateMatching) {
  PARALLAX_REQUIRE_DATASET(d, "middlebury_temple_sparse_ring");
  TempDir dir("temple_ann");
  auto [p, ev] = reconstructTemple(d, dir / "p", {{"match", {{"nearest_neighbours", "approximate"}}}}, "temple, approximate matching");
  EXPECT_LE(ev.rotation_mean_deg, 0.3);
  EXPECT_LE(ev.centre_rms_percent, 0.3);
  const int approximate = p.stages.at("match").summary["verified_matches"].get<int>();
  Pipeline().runStage(p, "match", {{"nearest_neighbours", "exact"}}, Progress(), /*force=*/true);
  const int exact = p.stages.at("match").summary["verified_matches"].get<int>();
  std::cout << "[ MEASURED ] temple verified matches: approximate " << approximate << ", exact " << exact << "\n";
  EXPECT_GE(approximate, 0.9 * exact);
  EXPECT_LE(approximate, 1.05 * exact);
}

// SfM from the known (calibrated) intrinsics, kept fixed: the poses only.
TEST(DatasetSparse, MiddleburyTempleWithKnownIntrinsics) {
  PARALLAX_REQUIRE_DATASET(d, "middlebury_temple_sparse_ring");
  TempDir dir("temple_known_k");
  Pipeline pipeline;
  Project p = Project::create(dir / "p", d);
  importKnownCameras(pipeline, p, d / "templeSR_par.txt", "middlebury", Progress(), /*intrinsics_only=*/true);
  EXPECT_TRUE(p.stages.at("sfm").params["keep_intrinsics"].get<bool>());
  for (const char* stage : {"features", "match", "sfm"}) pipeline.runStage(p, stage, {}, Progress());
  const Reconstruction rec = readColmapText(p.sparseDir());
  EXPECT_EQ(rec.numRegistered(), 16);
  // The intrinsics came back unchanged (to print precision).
  const auto known = readKnownIntrinsics(p.knownIntrinsicsPath());
  for (const auto& [id, img] : rec.images) {
    if (!img.registered) continue;
    const Camera& c = rec.cameras.at(img.camera_id);
    const Camera& k = known.at(img.name);
    EXPECT_NEAR(c.focalX(), 0.5 * (k.focalX() + k.focalY()), 1e-6) << img.name;
    EXPECT_NEAR(c.cx(), k.cx(), 1e-6) << img.name;
  }
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(d / "templeSR_par.txt", "middlebury"));
  report("temple, known intrinsics", ev);
  EXPECT_LE(ev.rotation_mean_deg, 0.3);   // measured 0.17 deg
  EXPECT_LE(ev.centre_rms_percent, 0.4);  // measured 0.28 % (fx and fy are averaged for bundle adjustment)
}

// Strecha's benchmark: every image registered, centres within 1 % of the scene extent.
static void checkStrecha(const fs::path& d, const std::string& tag, int images) {
  const Result r = reconstruct(d / "images", tag);
  EXPECT_EQ(r.summary["registered"].get<int>(), images);
  const PoseEvaluation ev = evaluatePoses(r.rec, readGroundTruth(d / "gt_dense_cameras", "strecha"));
  report(tag, ev);
  EXPECT_EQ(ev.registered, images);
  EXPECT_LE(ev.centre_rms_percent, 1.0);
  EXPECT_LE(ev.rotation_mean_deg, 0.5);
}

TEST(DatasetSparse, StrechaFountainP11) {
  PARALLAX_REQUIRE_DATASET(d, "strecha_fountain-P11");
  checkStrecha(d, "fountain", 11);
}

TEST(DatasetSparse, StrechaHerzJesusP8) {
  PARALLAX_REQUIRE_DATASET(d, "strecha_Herz-Jesus-P8");
  checkStrecha(d, "herzjesus", 8);
}

// Issue 33: sceaux's lens (a moderate field of view, strong barrel distortion) left with one
// radial term moved the principal point 121 px (4 % of the width) from K.txt's and turned every
// camera by about 2.2 degrees against COLMAP's models; a second radial term explains more (measured
// 0.350 px against 0.376 with the centre moved), so the centre stays where K.txt has it and the
// cameras where a run with it fixed puts them (measured 0.039 deg mean, 0.11 max).
TEST(DatasetSparse, SceauxCastle) {
  PARALLAX_REQUIRE_DATASET(d, "sceaux_castle");
  TempDir dir("sceaux");
  Project p = runAll(d, dir / "p");
  const auto& s = p.stages.at("sfm").summary;
  EXPECT_EQ(s["registered"].get<int>(), 11);
  EXPECT_LE(s["mean_reprojection_error_px"].get<double>(), 0.8);
  EXPECT_GT(s["points"].get<int>(), 3000);
  const Reconstruction rec = readColmapText(dir / "p" / "sparse");
  ASSERT_EQ(rec.cameras.size(), 1u);
  const Camera& c = rec.cameras.begin()->second;
  const double shift = std::hypot(c.cx() - 1416.0, c.cy() - 1064.0);  // K.txt: cx 1416, cy 1064
  Project fixed = runAll(d, dir / "fixed", {{"sfm", {{"refine_principal_point", false}}}});
  const Reconstruction held = readColmapText(dir / "fixed" / "sparse");
  GroundTruth as_held;
  for (const auto& [id, img] : held.images)
    if (img.registered) as_held[img.name] = {img.R(), img.center()};
  const PoseEvaluation ev = evaluatePoses(rec, as_held);
  std::cout << "[ MEASURED ] sceaux: principal point " << shift << " px from K.txt's (" << 100 * shift / c.width
            << " % of the width), focal " << c.focalX() << " px (K.txt 2906); against the run with it fixed: rotation mean "
            << ev.rotation_mean_deg << " deg, max " << ev.rotation_max_deg << "\n";
  EXPECT_LE(shift, 0.01 * c.width);
  EXPECT_EQ(ev.registered, 11);
  EXPECT_LE(ev.rotation_max_deg, 0.2);
  // Issue 35: up. The castle's facade, the plane most points lie on, stands vertical: up lies in it.
  std::vector<Eigen::Vector3d> points;
  const UprightEstimate up = uprightOf(rec, &points);
  const double facade = degreesBetween(up.up, dominantPlaneNormal(points));
  std::cout << "[ MEASURED ] sceaux's up: " << up.method << ", " << facade << " deg from the facade's normal\n";
  EXPECT_NEAR(facade, 90.0, 5.0);
}

TEST(DatasetSparse, BundlerKermit) {
  PARALLAX_REQUIRE_DATASET(d, "bundler_kermit");
  const Result r = reconstruct(d, "kermit");
  EXPECT_EQ(r.summary["registered"].get<int>(), 11);
  EXPECT_LE(r.summary["mean_reprojection_error_px"].get<double>(), 0.8);
  EXPECT_GT(r.summary["points"].get<int>(), 500);
  // Issue 35: up. The toy sits on a chair whose seat tilts; the level truth is the carpet, which
  // kermit007.jpg shows right of the chair (x >= 570, y >= 220: picked by eye in the photo).
  const std::vector<Eigen::Vector3d> carpet = pointsSeenIn(r.rec, "kermit007.jpg", 570, 220, 1e9, 1e9);
  ASSERT_GE(carpet.size(), 30u) << "too few points on the carpet to tell its plane";
  double flatness = 1;
  const Eigen::Vector3d floor = planeNormal(carpet, &flatness);
  const UprightEstimate up = uprightOfModel(r.rec);
  const double tilt = std::min(degreesBetween(up.up, floor), degreesBetween(up.up, -floor));
  std::cout << "[ MEASURED ] kermit's up: " << up.method << " (" << up.floor_points << " points), " << tilt
            << " deg from the carpet's normal (" << carpet.size() << " points, flatness " << flatness
            << "); the cameras alone " << std::min(degreesBetween(up.cameras_up, floor), degreesBetween(up.cameras_up, -floor))
            << " deg\n";
  EXPECT_LT(flatness, 0.1) << "the labelled carpet points are not a plane";
  EXPECT_EQ(up.method, "floor");
  EXPECT_LE(tilt, 5.0);
}

TEST(DatasetSparse, DisconnectedPhotoSetsGiveSeparateModels) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  PARALLAX_REQUIRE_DATASET(temple, "middlebury_temple_sparse_ring");
  TempDir dir("twosets");
  fs::create_directories(dir / "imgs");
  for (const auto& d : {kermit, temple})
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".jpg" || e.path().extension() == ".png") fs::copy_file(e.path(), dir / "imgs" / e.path().filename());
  // Two unrelated objects: the photos of one share no matches with the other's.
  Project p = runAll(dir / "imgs", dir / "p", {{"import", {{"camera_mode", "per-model"}}}});
  const auto& s = p.stages.at("sfm").summary;
  EXPECT_EQ(s["models"].get<int>(), 2);
  EXPECT_EQ(s["registered"].get<int>(), 16);  // the larger model first: the temple
  ASSERT_TRUE(s.contains("other_models"));
  EXPECT_EQ(s["other_models"][0]["registered"].get<int>(), 11);
  EXPECT_TRUE(fs::exists(dir / "p" / "sparse" / "models" / "1" / "images.txt"));
  EXPECT_EQ(s["unregistered"].size(), 11u);  // kermit's photos are not in the main model
}

TEST(DatasetSparse, MixedImageSizesGetTheirOwnCameraAndRegister) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  TempDir dir("mixed");
  fs::create_directories(dir / "imgs");
  for (const auto& e : fs::directory_iterator(kermit))
    if (e.path().extension() == ".jpg") fs::copy_file(e.path(), dir / "imgs" / e.path().filename());
  // One photo at another size (PNG, so without EXIF): its own camera, focal from the fallback.
  const cv::Mat img = cv::imread((kermit / "kermit005.jpg").string());
  cv::Mat small;
  cv::resize(img, small, cv::Size(), 0.75, 0.75, cv::INTER_AREA);
  fs::remove(dir / "imgs" / "kermit005.jpg");
  cv::imwrite((dir / "imgs" / "kermit005.png").string(), small);
  Project p = runAll(dir / "imgs", dir / "p");
  EXPECT_EQ(p.stages.at("import").summary["cameras"].get<int>(), 2);
  EXPECT_EQ(p.stages.at("sfm").summary["registered"].get<int>(), 11);
  const Reconstruction rec = readColmapText(dir / "p" / "sparse");
  EXPECT_EQ(rec.cameras.size(), 2u);
}

// The robovision ring from its 12 calibrated cameras' intrinsics, kept fixed.
TEST(DatasetSparse, RobovisionRingWithKnownIntrinsics) {
  PARALLAX_REQUIRE_DATASET(d, "robovision_ring12");
  TempDir dir("robovision_known_k");
  Pipeline pipeline;
  Project p = Project::create(dir / "p", d / "images");
  importKnownCameras(pipeline, p, d / "images", "robovision", Progress(), /*intrinsics_only=*/true);
  for (const char* stage : {"features", "match", "sfm"}) pipeline.runStage(p, stage, {}, Progress());
  const Reconstruction rec = readColmapText(p.sparseDir());
  EXPECT_EQ(rec.numRegistered(), 12);
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(d / "images", "robovision"));
  report("robovision, known intrinsics", ev);
  EXPECT_EQ(ev.registered, 12);
  EXPECT_LE(ev.rotation_mean_deg, 0.5);   // measured 0.26 deg
  EXPECT_LE(ev.centre_rms_percent, 1.0);  // measured 0.44 %
}

// The same ring without its intrinsics (PNGs, no EXIF): a ring of cameras around one point is a
// critical configuration for focal length from fundamental matrices (their cost is flat, minimum
// at 739 px), so the mapper starts from the guess (1.2 x 1280 px) and bundle adjustment finds the
// focal length (measured 3302 px; the calibrations say about 3300 to 3330): 12 of 12 (was 9 with the F focal).
TEST(DatasetSparse, RobovisionRingWithoutIntrinsicsFindsTheFocalLength) {
  PARALLAX_REQUIRE_DATASET(d, "robovision_ring12");
  TempDir dir("robovision_no_k");
  Project p = runAll(d / "images", dir / "p");
  const Reconstruction rec = readColmapText(p.sparseDir());
  EXPECT_EQ(rec.numRegistered(), 12);
  ASSERT_EQ(rec.cameras.size(), 1u);
  const double f = rec.cameras.begin()->second.focalX();
  std::printf("robovision without intrinsics: focal %.1f px\n", f);
  EXPECT_NEAR(f, 3323.0, 70.0);
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(d / "images", "robovision"));
  report("robovision, no intrinsics", ev);
  EXPECT_EQ(ev.registered, 12);
  EXPECT_LE(ev.rotation_mean_deg, 1.0);   // measured 0.56 deg
  EXPECT_LE(ev.centre_rms_percent, 1.0);  // measured 0.50 %
}

// KITTI 06's 51 left frames as a video: sequential matching with loop detection (retrieval),
// intrinsics from P0, both mappers. The drive is nearly straight, so a similarity fitted to the centres leaves the
// roll about the road undetermined: the rotations are judged frame to frame (alignment-free), the
// centres after the alignment, and the distance driven between frames against poses.txt.
TEST(DatasetSparse, KittiLeftFramesAsASequence) {
  PARALLAX_REQUIRE_DATASET(k, "kitti_odometry_06_stereo");
  TempDir dir("kitti_sequence");
  Pipeline pipeline;
  Project p = Project::create(dir / "p", k / "image_l");
  importKnownCameras(pipeline, p, k, "kitti", Progress(), /*intrinsics_only=*/true);
  pipeline.runStage(p, "features", {}, Progress());
  const auto m = pipeline.runStage(p, "match", {{"mode", "sequential"}, {"loop_detection", true}}, Progress());
  EXPECT_EQ(m.summary["mode"].get<std::string>(), "sequential + loop detection");
  const GroundTruth gt = readGroundTruth(k / "poses.txt", "kitti");
  // Both mappers on the same matches: incremental (measured: frame to frame 0.039 deg, 0.26 %;
  // centres 0.16 %) and global (0.001 deg from the incremental result's rotations; centres 0.18 %).
  for (const std::string mapper : {"incremental", "global"}) {
    const auto r = pipeline.runStage(p, "sfm", {{"mapper", mapper}}, Progress());
    EXPECT_EQ(r.summary["mapper"].get<std::string>(), mapper);
    const Reconstruction rec = readColmapText(p.sparseDir());
    EXPECT_EQ(rec.numRegistered(), 51) << mapper;
    const PoseEvaluation ev = evaluatePoses(rec, gt);
    report("kitti 06 left, sequence, " + mapper, ev);
    EXPECT_EQ(ev.registered, 51) << mapper;
    EXPECT_LE(ev.centre_rms_percent, 0.5) << mapper;
    std::map<std::string, const Image*> by_name;
    for (const auto& [id, img] : rec.images)
      if (img.registered) by_name[img.name] = &img;
    double rot_sum = 0, rot_max = 0, step_sum = 0, gt_step_sum = 0;
    std::vector<double> ours_steps, gt_steps;
    int n = 0;
    for (auto it = by_name.begin(); std::next(it) != by_name.end(); ++it) {
      const Image& a = *it->second;
      const Image& b = *std::next(it)->second;
      const GtPose& ga = gt.at(a.name);
      const GtPose& gb = gt.at(b.name);
      // Relative rotation a -> b, ours against the truth.
      const Eigen::Matrix3d d = (b.R() * a.R().transpose()) * (gb.R * ga.R.transpose()).transpose();
      const double e = rotationAngleDeg(d);
      rot_sum += e;
      rot_max = std::max(rot_max, e);
      ours_steps.push_back((b.center() - a.center()).norm());
      gt_steps.push_back((gb.C - ga.C).norm());
      step_sum += ours_steps.back();
      gt_step_sum += gt_steps.back();
      ++n;
    }
    ASSERT_GT(n, 0);
    // Steps in metres (ours scaled to the same total length): the relative translation error.
    double step_err = 0;
    for (int i = 0; i < n; ++i) step_err += std::abs(ours_steps[i] * gt_step_sum / step_sum - gt_steps[i]) / gt_steps[i];
    step_err /= n;
    std::cout << "[ MEASURED ] kitti 06 left, " << mapper << ": frame-to-frame rotation error mean " << rot_sum / n << " deg, max "
              << rot_max << "; frame-to-frame distance error " << 100 * step_err << " %; " << m.summary["pairs"] << " pairs, sfm "
              << r.seconds << " s\n";
    EXPECT_LE(rot_sum / n, 0.1) << mapper;
    EXPECT_LE(rot_max, 0.3) << mapper;
    EXPECT_LE(step_err, 0.015) << mapper;
  }
}
