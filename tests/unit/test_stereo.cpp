// Stereo-rig building blocks: KITTI calibration and poses, keyframes, the stereo covariance, the
// radius outlier filter, and the whole fusion on a rendered stereo sequence with a known surface.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "base/error.h"
#include "mvs/fusion.h"
#include "stereo/stereo_fusion.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {
void writeText(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }
const char* kP0 = "7.070912e+02 0 6.018873e+02 0 0 7.070912e+02 1.831104e+02 0 0 0 1 0";
const char* kP1 = "7.070912e+02 0 6.018873e+02 -3.798145e+02 0 7.070912e+02 1.831104e+02 0 0 0 1 0";
}  // namespace

TEST(KittiCalib, ReadsLabelledAndBareLinesAndNamesWhatIsWrong) {
  TempDir dir("calib");
  writeText(dir / "bare.txt", std::string(kP0) + "\n" + kP1);  // no newline at the end, as in the data set
  writeText(dir / "labelled.txt", std::string("P0: ") + kP0 + "\nP1: " + kP1 + "\nP2: " + kP0 + "\n");
  for (const char* f : {"bare.txt", "labelled.txt"}) {
    const StereoRig r = readKittiCalib(dir / f);
    EXPECT_NEAR(r.fx, 707.0912, 1e-9) << f;
    EXPECT_NEAR(r.cy, 183.1104, 1e-9) << f;
    EXPECT_NEAR(r.baseline, 379.8145 / 707.0912, 1e-9) << f;
  }
  writeText(dir / "no_p1.txt", std::string("P0: ") + kP0 + "\n");
  writeText(dir / "short.txt", std::string(kP0) + "\n1 2 3\n");
  writeText(dir / "left_of.txt", std::string(kP0) + "\n7.070912e+02 0 6.018873e+02 3.798145e+02 0 7.070912e+02 1.831104e+02 0 0 0 1 0\n");
  auto message = [&](const char* f) {
    try {
      readKittiCalib(dir / f);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("no_p1.txt").find("no P1"), std::string::npos) << message("no_p1.txt");
  EXPECT_NE(message("no_p1.txt").find("no_p1.txt"), std::string::npos);
  EXPECT_NE(message("short.txt").find("short.txt:2"), std::string::npos) << message("short.txt");
  EXPECT_NE(message("left_of.txt").find("positive baseline"), std::string::npos) << message("left_of.txt");
}

TEST(KittiPoses, CameraToWorldBecomesWorldToCameraAndKeyframesFollowMotion) {
  TempDir dir("poses");
  // Frames 0.2 m apart along z, the last one turned 10 degrees about y.
  std::string text;
  for (int i = 0; i < 10; ++i) {
    const double a = i == 9 ? 10.0 * M_PI / 180 : 0.0, z = i == 9 ? 1.6 : 0.2 * i;
    char line[256];
    std::snprintf(line, sizeof line, "%.9f 0 %.9f 0 0 1 0 0 %.9f 0 %.9f %.9f\n", std::cos(a), std::sin(a), -std::sin(a), std::cos(a), z);
    text += line;
  }
  writeText(dir / "poses.txt", text);
  const auto p = readKittiPoses(dir / "poses.txt");
  ASSERT_EQ(p.size(), 10u);
  std::vector<StereoFrame> frames(10);
  for (int i = 0; i < 10; ++i) {
    frames[i].has_pose = true, frames[i].R = p[i].first, frames[i].t = p[i].second;
    EXPECT_NEAR((frames[i].centre() - Eigen::Vector3d(0, 0, i == 9 ? 1.6 : 0.2 * i)).norm(), 0, 1e-9);
  }
  // 0.5 m apart: frames 0, 3, 6; frame 9 is only 0.4 m from 6 but turned 10 degrees.
  EXPECT_EQ(chooseKeyframes(frames, 0.5, 5.0), (std::vector<int>{0, 3, 6, 9}));
  EXPECT_EQ(chooseKeyframes(frames, 0.5, 45.0), (std::vector<int>{0, 3, 6}));
  writeText(dir / "bad.txt", "1 0 0 0 0 1 0 0 0 0 2 0\n");
  EXPECT_THROW(readKittiPoses(dir / "bad.txt"), Error);
}

TEST(StereoUncertainty, JacobianIsTheDerivativeAndDepthVarianceGrowsWithTheFourthPower) {
  StereoRig rig;
  rig.fx = 700, rig.fy = 690, rig.cx = 600, rig.cy = 180, rig.baseline = 0.54, rig.width = 1226, rig.height = 370;
  const StereoErrors e;
  const double u = 900, v = 250, d = 20;
  const Eigen::Matrix3d J = stereoJacobian(rig, u, v, d);
  const double h = 1e-5;
  for (int c = 0; c < 3; ++c) {
    Eigen::Vector3d a(u, v, d), b(u, v, d);
    a[c] += h, b[c] -= h;
    const Eigen::Vector3d numeric = (stereoPoint(rig, a[0], a[1], a[2]) - stereoPoint(rig, b[0], b[1], b[2])) / (2 * h);
    EXPECT_LT((numeric - J.col(c)).norm(), 1e-6 * J.col(c).norm() + 1e-9) << "column " << c;
  }
  EXPECT_NEAR(stereoCovarianceTrace(rig, e, u, v, d), stereoCovariance(rig, e, u, v, d).trace(), 1e-9);
  // At the principal point the depth variance is (fx b sigma_m)^2 / d^4: half the disparity, 16 times.
  const double near = stereoCovariance(rig, e, rig.cx, rig.cy, 40)(2, 2), far = stereoCovariance(rig, e, rig.cx, rig.cy, 20)(2, 2);
  EXPECT_NEAR(far / near, 16.0, 1e-9);
  EXPECT_NEAR(std::sqrt(near), rig.fx * rig.baseline * e.sigma_matching / (40.0 * 40.0), 1e-12);
}

TEST(RadiusOutliers, DropsLonePointsAndKeepsASurface) {
  PointCloud c;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) c.xyz.push_back({i * 0.05f, j * 0.05f, 0});
  c.xyz.push_back({5, 5, 5});
  c.xyz.push_back({5.1f, 5, 5});  // a pair: each has one neighbour only
  c.xyz.push_back({-3, 0, 0});
  removeRadiusOutliers(c, 0.12, 3);
  EXPECT_EQ(c.size(), 400u);
  for (const auto& p : c.xyz) EXPECT_LT(p.norm(), 2.0f);
}

// A rendered stereo sequence: a textured wall 8 m ahead and a textured floor 1.5 m below the rig,
// the rig moving forward 0.5 m per frame. The fused points must lie on the true surfaces.
TEST(StereoFusion, RenderedSequenceFusesOntoTheTrueSurfaces) {
  TempDir dir("rig");
  StereoSequence seq;
  seq.rig.fx = seq.rig.fy = 400, seq.rig.cx = 319.5, seq.rig.cy = 119.5, seq.rig.baseline = 0.5, seq.rig.width = 640, seq.rig.height = 240;
  seq.left_dir = dir / "l", seq.right_dir = dir / "r";
  fs::create_directories(seq.left_dir), fs::create_directories(seq.right_dir);
  // Texture: smooth noise on the surface coordinates (a lattice of random values, bilinear).
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0, 255);
  const int L = 512;
  std::vector<float> lattice(L * L);
  for (auto& x : lattice) x = U(rng);
  auto texture = [&](double a, double b) {
    const double s = 20.0;  // lattice cells per metre
    double x = std::fmod(a * s + 10 * L, L), y = std::fmod(b * s + 10 * L, L);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const double fx = x - x0, fy = y - y0;
    auto at = [&](int i, int j) { return lattice[(j % L) * L + (i % L)]; };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
  };
  const double wall_z = 8.0, floor_y = 1.5;
  auto render = [&](const Eigen::Vector3d& c, const std::string& name, const fs::path& out) {
    cv::Mat img(seq.rig.height, seq.rig.width, CV_8U);
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const Eigen::Vector3d ray((x - seq.rig.cx) / seq.rig.fx, (y - seq.rig.cy) / seq.rig.fy, 1.0);
        double tw = (wall_z - c.z()) / ray.z(), tf = ray.y() > 0 ? (floor_y - c.y()) / ray.y() : 1e9;
        const Eigen::Vector3d p = c + std::min(tw, tf) * ray;
        img.at<uchar>(y, x) = cv::saturate_cast<uchar>(tw < tf ? texture(p.x(), p.y()) : texture(p.x(), p.z()));
      }
    cv::imwrite((out / name).string(), img);
  };
  for (int i = 0; i < 6; ++i) {
    StereoFrame f;
    f.left = f.right = "f" + std::to_string(i) + ".png";
    f.has_pose = true;
    f.t = -Eigen::Vector3d(0, 0, 0.5 * i);  // R = I: centre (0, 0, 0.5 i)
    render(f.centre(), f.left, seq.left_dir);
    render(f.centre() + Eigen::Vector3d(seq.rig.baseline, 0, 0), f.right, seq.right_dir);
    seq.frames.push_back(f);
  }
  StereoFusionOptions o;
  o.disparity.max_disparity = 64;
  StereoFusionReport report;
  const PointCloud cloud = fuseStereoSequence(seq, chooseKeyframes(seq.frames, 0.5, 5), o, Progress(), report);
  ASSERT_EQ(report.keyframes.size(), 6u);
  ASSERT_GT(cloud.size(), 2000u);
  // Distance to the nearer true surface (wall z = 8, floor y = 1.5 in front of the wall).
  std::vector<double> err;
  for (const auto& p : cloud.xyz) err.push_back(std::min(std::abs(p.z() - wall_z), std::abs(p.y() - floor_y)));
  std::sort(err.begin(), err.end());
  const double median = err[err.size() / 2], p95 = err[err.size() * 95 / 100];
  std::printf("rendered rig: %zu points, median error %.4f m, 95th percentile %.4f m\n", cloud.size(), median, p95);
  // A disparity error of a quarter pixel at the wall (d = fx b / 8 m = 25 px) is 8 cm of depth.
  EXPECT_LT(median, 0.03);
  EXPECT_LT(p95, 0.15);
  for (const auto& k : report.keyframes) {
    std::printf("  %s: disparity %ld seen %ld geometric %ld photometric %ld fused %ld\n", k.name.c_str(), k.disparity, k.seen, k.geometric,
                k.photometric, k.fused);
    EXPECT_GT(k.geometric, (k.disparity - k.seen) / 3) << k.name;  // the poses are exact: neighbours agree
    EXPECT_LE(k.photometric, k.geometric);
    EXPECT_LE(k.fused, k.photometric);
  }
  // Visibility masks: later keyframes skip what earlier ones already reconstructed.
  EXPECT_GT(report.keyframes[2].seen, 0);
  // Cancelling stops the fusion.
  CancelToken token;
  int reports = 0;
  Progress cancelling([&](double, const std::string&) { if (++reports == 2) token.cancel(); }, token);
  EXPECT_THROW(fuseStereoSequence(seq, chooseKeyframes(seq.frames, 0.5, 5), o, cancelling, report), Cancelled);
}
