// The stereo rig on real data: disparity quality on Middlebury cones and teddy, KITTI odometry 06
// fused from frames 0-45 and checked against frames 46-50, the stage on all 51 frames through the
// CLI (on to a mesh), T_photo 0.2 against 0.8, cancelling, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "eval/disparity_eval.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "pipeline/stereo_project.h"
#include "stereo/stereo_fusion.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {

StereoSequence kitti(const fs::path& k) { return readStereoSequence(k / "image_l", k / "image_r", k / "calib.txt", k / "poses.txt"); }

}  // namespace

// Bounds: OpenCV's semi-global matcher (block 5, no filter) measured 6.23 % bad pixels on cones and
// 9.20 % on teddy (> 1 px off or no disparity, non-occluded pixels), density 97 %; the bounds leave
// 1.5 points for library version drift. Semi-global matching's published figures (Hirschmueller
// 2008, 1 px) are 2.6 % and 6.0 % after its own hole filling: a bound near 8 / 11 % means the
// matcher works as it should, a broken one (wrong image order, no left padding) is at 15 % or more.
TEST(MiddleburyStereo, ConesAndTeddyBadPixelRates) {
  PARALLAX_REQUIRE_DATASET(mb, "middlebury_stereo_2003");
  const std::map<std::string, double> bound = {{"cones", 7.75}, {"teddy", 10.75}};
  for (const auto& [scene, max_bad] : bound) {
    const fs::path d = mb / scene;
    const cv::Mat l = cv::imread((d / "im2.png").string(), cv::IMREAD_GRAYSCALE), r = cv::imread((d / "im6.png").string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(l.empty() || r.empty()) << d;
    const cv::Mat gl = readGroundTruthDisparity(d / "disp2.pgm"), gr = readGroundTruthDisparity(d / "disp6.pgm");
    DisparityOptions o;
    o.max_disparity = 64;
    const DisparityEvaluation e = evaluateDisparity(computeDisparity(l, r, o), gl, gr);
    o.wls = true;
    const DisparityEvaluation w = evaluateDisparity(computeDisparity(l, r, o), gl, gr);
    std::printf("%s: %ld non-occluded pixels; SGBM bad %.2f %% (density %.2f %%, bad where matched %.2f %%); with WLS bad %.2f %% (density %.2f %%)\n",
                scene.c_str(), e.pixels, e.bad_percent(), e.density_percent(), e.bad_percent_of_matched(), w.bad_percent(), w.density_percent());
    EXPECT_GT(e.pixels, 100000) << scene;
    EXPECT_LT(e.bad_percent(), max_bad) << scene;
    EXPECT_GT(e.density_percent(), 95.0) << scene;
    // WLS fills the disparity (measured 99.8 %) at some cost in accuracy (8.6 % / 14.7 % bad).
    EXPECT_GT(w.density_percent(), 99.0) << scene;
    EXPECT_LT(w.bad_percent(), max_bad + 6.0) << scene;
  }
}

// Frames 0-45 fused; frames 46-50 (never used) see the same street: where the cloud and their own
// stereo depth meet, the depths must agree. Bound: stereo depth at 1 px matching error is off by
// 1 px / d relatively (2.6 % at 10 m, d = 38 px); measured medians 0.9 % (frame 46) to 2.2 % (frame
// 50, farther from the cloud), bound 3 %. With a wrong pose (1 m sideways) the same comparison must
// fail (measured 5.2 %; the flat road hides much of a sideways shift): the check sees misalignment.
TEST(KittiStereo, CloudOfFrames0To45AgreesWithFrames46To50) {
  PARALLAX_REQUIRE_DATASET(k, "kitti_odometry_06_stereo");
  StereoSequence seq = kitti(k);
  ASSERT_EQ(seq.frames.size(), 51u);
  std::vector<StereoFrame> first(seq.frames.begin(), seq.frames.begin() + 46);
  StereoFusionOptions o;
  StereoFusionReport report;
  const PointCloud cloud = fuseStereoSequence(seq, chooseKeyframes(first, 0.5, 5.0), o, Progress(), report);
  ASSERT_EQ(report.keyframes.size(), 46u);
  std::printf("frames 0-45: %zu points\n%s", cloud.size(), report.table().c_str());
  EXPECT_GT(cloud.size(), 200000u);
  // The poses line the keyframes up: in every keyframe a good share of the points is confirmed by
  // both neighbours (measured 15-25 %; a pose off by a metre gives almost none).
  for (const auto& kr : report.keyframes) EXPECT_GT(kr.geometric, kr.disparity / 12) << kr.name;
  for (int i = 46; i <= 50; ++i) {
    const DepthAgreement a = cloudDepthAgreement(cloud, seq, seq.frames[i], o.disparity);
    std::printf("frame %d: %ld pixels compared, median relative depth error %.4f\n", i, a.pixels, a.median_relative);
    // The cloud is thinned to 5 cm cubes and the car drives on: frame 50 overlaps least (3,064 px).
    EXPECT_GT(a.pixels, 2000) << "frame " << i;
    EXPECT_LT(a.median_relative, 0.03) << "frame " << i;
  }
  StereoFrame wrong = seq.frames[48];
  wrong.t += Eigen::Vector3d(1.0, 0, 0);  // 1 m sideways
  const DepthAgreement bad = cloudDepthAgreement(cloud, seq, wrong, o.disparity);
  std::printf("frame 48 with its pose 1 m sideways: median relative depth error %.4f\n", bad.median_relative);
  EXPECT_GT(bad.median_relative, 0.04);
}

// The stage through the CLI on all 51 frames, on to a mesh; then T_photo 0.2 and 0.8 (the paper's
// Table I): a stricter photometric check keeps fewer points.
TEST(KittiStereo, StageOnAll51FramesThroughTheCliAndOnToAMesh) {
  PARALLAX_REQUIRE_DATASET(k, "kitti_odometry_06_stereo");
  TempDir dir("kitti-stage");
  const fs::path p = dir / "project";
  std::string out;
  const std::string cli = cliPath();
  ASSERT_EQ(runCommand(cli + " import-stereo " + p.string() + " --left " + (k / "image_l").string() + " --right " + (k / "image_r").string() +
                           " --calib " + (k / "calib.txt").string() + " --poses " + (k / "poses.txt").string(), &out), 0) << out;
  ASSERT_EQ(runCommand(cli + " run --project " + p.string() + " --until mesh --mesh.depth 9", &out), 0) << out;
  EXPECT_NE(out.find("stereo-rig done"), std::string::npos) << out;
  EXPECT_NE(out.find("dense     not used by this project"), std::string::npos) << out;
  EXPECT_NE(out.find("ms per keyframe: stereo"), std::string::npos) << out;
  const Project project = Project::open(p);
  const auto& s = project.stages.at("stereo-rig").summary;
  EXPECT_EQ(s.value("keyframes", 0), 51);
  EXPECT_GT(s.value("points", 0), 200000);
  const nlohmann::json report = nlohmann::json::parse(readTextFile(p / "dense" / "summary.json"));
  ASSERT_EQ(report.at("per_keyframe").size(), 51u);
  for (const auto& kf : report["per_keyframe"]) {
    EXPECT_GT(kf["points"]["disparity"].get<long>(), 250000) << kf["name"];
    EXPECT_GT(kf["points"]["fused"].get<long>(), 1000) << kf["name"];
  }
  EXPECT_EQ(readCloudPly(p / "dense" / "fused.ply").size(), s.value("points", size_t(0)));
  EXPECT_GT(project.stages.at("mesh").summary.value("faces", 0), 50000);
  // dense/sparse holds the keyframes' cameras (texture reads them), dense/images their photos.
  EXPECT_TRUE(fs::exists(p / "dense" / "sparse" / "images.txt"));
  EXPECT_TRUE(fs::exists(p / "dense" / "images" / "000050.png"));
  // parallax-cli render draws the stereo cloud of the project (points mode, no X server).
  const fs::path png = dir / "street.png";
  ASSERT_EQ(runCommand("env -u DISPLAY " + cli + " render " + p.string() + " --mode points --view top --size 640x480 --out " + png.string(), &out), 0) << out;
  const cv::Mat shot = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(shot.empty());
  const double covered = cv::countNonZero(shot > 40) / static_cast<double>(shot.total());
  std::printf("render of the stereo cloud from the top: %.1f %% of the picture covered\n", 100 * covered);
  EXPECT_GT(covered, 0.03);

  long photometric[2];
  const char* thresholds[2] = {"0.2", "0.8"};
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(runCommand(cli + " stereo-rig " + p.string() + " --stereo-rig.min_photo " + thresholds[i], &out), 0) << out;
    const nlohmann::json r = nlohmann::json::parse(readTextFile(p / "dense" / "summary.json"));
    photometric[i] = r["per_keyframe_mean"]["points"]["photometric"].get<long>();
    std::printf("T_photo %s: %s\n", thresholds[i], r["per_keyframe_mean"].dump().c_str());
  }
  EXPECT_GT(photometric[0], 2 * photometric[1]);

  // The same poses as a COLMAP text model (this project's sparse/): the same cloud.
  const fs::path q = dir / "from_colmap";
  ASSERT_EQ(runCommand(cli + " import-stereo " + q.string() + " --left " + (k / "image_l").string() + " --right " + (k / "image_r").string() +
                           " --calib " + (k / "calib.txt").string() + " --poses " + (p / "sparse").string() + " -q", &out), 0) << out;
  ASSERT_EQ(runCommand(cli + " stereo-rig " + q.string() + " -q", &out), 0) << out;
  const size_t colmap_points = Project::open(q).stages.at("stereo-rig").summary.value("points", size_t(0));
  EXPECT_NEAR(static_cast<double>(colmap_points), s.value("points", 0.0), 0.001 * s.value("points", 0.0));
}

TEST(KittiStereo, CancellingLeavesTheProjectAsItWas) {
  PARALLAX_REQUIRE_DATASET(k, "kitti_odometry_06_stereo");
  TempDir dir("kitti-cancel");
  Pipeline pipeline;
  Project project = Project::create(dir / "p", k / "image_l");
  importStereoSequence(pipeline, project, kitti(k), Progress());
  const std::string before = readTextFile(project.jsonPath());
  CancelToken token;
  int reports = 0;
  Progress cancelling([&](double, const std::string&) { if (++reports == 5) token.cancel(); }, token);
  EXPECT_THROW(pipeline.runStage(project, "stereo-rig", {}, cancelling), Cancelled);
  EXPECT_EQ(readTextFile(project.jsonPath()), before);
  EXPECT_FALSE(fs::exists(project.denseDir() / "fused.ply"));
  for (const auto& e : fs::directory_iterator(project.dir())) EXPECT_EQ(e.path().filename().string().find(".dense.staged"), std::string::npos);
}

// Bad input: a clear message naming the file, exit 1, and no project written.
TEST(KittiStereo, BadSequencesAreRefusedWithTheReason) {
  PARALLAX_REQUIRE_DATASET(k, "kitti_odometry_06_stereo");
  TempDir dir("kitti-bad");
  // A five-frame copy to spoil in different ways.
  auto make = [&](const std::string& name) {
    copyKittiFrames(k, dir / name, 5);
    return dir / name;
  };
  const std::string cli = cliPath();
  auto run = [&](const fs::path& s, std::string* out) {
    return runCommand(cli + " import-stereo " + (s / "project").string() + " --left " + (s / "l").string() + " --right " +
                          (s / "r").string() + " --calib " + (s / "calib.txt").string() + " --poses " + (s / "poses.txt").string(), out);
  };
  std::string out;
  const fs::path good = make("good");
  ASSERT_EQ(run(good, &out), 0) << out;

  const fs::path missing = make("missing");
  fs::remove(missing / "r" / "000003.png");
  EXPECT_EQ(run(missing, &out), 1) << out;
  EXPECT_NE(out.find("r/000003.png: missing"), std::string::npos) << out;

  const fs::path counts = make("counts");
  {
    std::ofstream extra(counts / "poses.txt", std::ios::app);
    extra << "1 0 0 0 0 1 0 0 0 0 1 9\n";
  }
  EXPECT_EQ(run(counts, &out), 1) << out;
  EXPECT_NE(out.find("poses.txt: has 6 poses for 5 stereo frames"), std::string::npos) << out;

  const fs::path no_p1 = make("no_p1");
  {
    std::ifstream in(no_p1 / "calib.txt");
    std::string p0;
    std::getline(in, p0);
    in.close();
    std::ofstream(no_p1 / "calib.txt") << p0 << "\n";
  }
  EXPECT_EQ(run(no_p1, &out), 1) << out;
  EXPECT_NE(out.find("calib.txt: has no P1"), std::string::npos) << out;

  const fs::path sizes = make("sizes");
  {
    cv::Mat im = cv::imread((sizes / "r" / "000002.png").string(), cv::IMREAD_UNCHANGED);
    cv::resize(im, im, cv::Size(im.cols / 2, im.rows / 2));
    cv::imwrite((sizes / "r" / "000002.png").string(), im);
  }
  EXPECT_EQ(run(sizes, &out), 1) << out;
  EXPECT_NE(out.find("r/000002.png: is 613x185 but the sequence's photos are 1226x370"), std::string::npos) << out;

  for (const char* s : {"missing", "counts", "no_p1", "sizes"}) EXPECT_FALSE(fs::exists(dir / s / "project" / "project.json")) << s;
}

// No odometry: sfm finds the left cameras' poses (intrinsics fixed from P0), stereo-rig brings
// them to metres with the baseline. On frames 0-20 (21 frames, to keep CI short: all 51 take 130 s,
// +0.73 %) the distance driven must match poses.txt (measured +0.81 %; bound 3 %).
TEST(KittiStereo, WithoutOdometrySfmPosesAreScaledByTheBaseline) {
  PARALLAX_REQUIRE_DATASET(k, "kitti_odometry_06_stereo");
  TempDir dir("kitti-sfm");
  const int frames = 21;
  copyKittiFrames(k, dir.path(), frames);
  const fs::path p = dir / "project";
  std::string out;
  const std::string cli = cliPath();
  ASSERT_EQ(runCommand(cli + " import-stereo " + p.string() + " --left " + (dir / "l").string() + " --right " +
                           (dir / "r").string() + " --calib " + (dir / "calib.txt").string(), &out), 0) << out;
  EXPECT_NE(out.find("no poses given"), std::string::npos) << out;
  ASSERT_EQ(runCommand(cli + " run --project " + p.string() + " --until stereo-rig", &out), 0) << out;
  EXPECT_NE(out.find("sfm       done"), std::string::npos) << out;
  const Reconstruction scaled = readColmapText(p / "dense" / "sparse");
  const auto truth = readKittiPoses(k / "poses.txt");
  std::map<std::string, Eigen::Vector3d> ours;
  for (const auto& [id, img] : scaled.images) ours[img.name] = img.center();
  ASSERT_TRUE(ours.count("000000.png") && ours.count("000020.png")) << ours.size() << " keyframes";
  auto centre = [&](int i) { return Eigen::Vector3d(-truth[i].first.transpose() * truth[i].second); };
  const double driven = (centre(frames - 1) - centre(0)).norm(), measured = (ours["000020.png"] - ours["000000.png"]).norm();
  std::printf("driven %.3f m (poses.txt), %.3f m from sfm scaled by the baseline (%+.2f %%)\n", driven, measured, 100 * (measured / driven - 1));
  EXPECT_NEAR(measured / driven, 1.0, 0.03);
  EXPECT_GT(Project::open(p).stages.at("stereo-rig").summary.value("points", 0), 50000);
}

// Bench, not CI (tests/bench/stereo_rig.sh): our PatchMatch dense stage on the left photos of
// frames 0-45, against frames 46-50 like the stereo rig's cloud: points, agreement, time. With the
// given poses and no sparse points, PatchMatch finds no depth range for a car driving straight
// (measured: 3,115 points); so sfm (intrinsics from P0) gives poses and sparse points, and the cloud
// is brought to poses.txt's frame by the cameras (rotation from their orientations, since the centres
// lie nearly on a line; scale from the distance driven).
TEST(DatasetStereoLong, PatchMatchOnFrames0To45ForComparison) {
  PARALLAX_REQUIRE_DATASET(k, "kitti_odometry_06_stereo");
  TempDir dir("kitti-patchmatch");
  copyKittiFrames(k, dir.path(), 46);
  const fs::path images = dir / "l";
  const fs::path p = dir / "project";
  std::string out;
  const std::string cli = cliPath();
  ASSERT_EQ(runCommand(cli + " import-cameras " + p.string() + " --images " + images.string() + " --intrinsics-only --format kitti " + k.string(), &out), 0) << out;
  ASSERT_EQ(runCommand(cli + " run --project " + p.string() + " --until dense", &out), 0) << out;
  const Project project = Project::open(p);
  PointCloud cloud = readCloudPly(p / "dense" / "fused.ply");
  const StereoSequence seq = kitti(k);
  const Reconstruction rec = readColmapText(p / "sparse");
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d c_ours = Eigen::Vector3d::Zero(), c_truth = Eigen::Vector3d::Zero();
  std::map<std::string, std::pair<Eigen::Vector3d, Eigen::Vector3d>> centres;  // ours, truth
  for (const auto& [id, img] : rec.images) {
    if (!img.registered) continue;
    const int i = std::stoi(img.name.substr(0, 6));
    sum += seq.frames[i].R.transpose() * img.R();  // X_truth ~ Ra X_ours: R_ours = R_truth Ra
    centres[img.name] = {img.center(), seq.frames[i].centre()};
    c_ours += img.center(), c_truth += seq.frames[i].centre();
  }
  ASSERT_GE(centres.size(), 10u);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d Ra = svd.matrixU() * svd.matrixV().transpose();
  if (Ra.determinant() < 0) Ra = -Ra;
  c_ours /= centres.size(), c_truth /= centres.size();
  double d_ours = 0, d_truth = 0;
  for (const auto& [n, c] : centres) d_ours += (c.first - c_ours).norm(), d_truth += (c.second - c_truth).norm();
  const double scale = d_truth / d_ours;
  for (auto& x : cloud.xyz) x = (scale * Ra * (x.cast<double>() - c_ours) + c_truth).cast<float>();
  std::printf("PatchMatch dense (sfm poses, %zu of 46 registered, scale %.4f), frames 0-45: %zu points; sfm %.1f s, dense %.1f s\n",
              centres.size(), scale, cloud.size(), project.stages.at("sfm").seconds, project.stages.at("dense").seconds);
  for (int i = 46; i <= 50; ++i) {
    const DepthAgreement a = cloudDepthAgreement(cloud, seq, seq.frames[i], DisparityOptions());
    std::printf("frame %d: %ld pixels compared, median relative depth error %.4f\n", i, a.pixels, a.median_relative);
    EXPECT_GT(a.pixels, 0);
  }
}
