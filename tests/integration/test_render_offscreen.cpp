// `parallax-cli render` with DISPLAY unset: a real model (the temple's sparse cloud and cameras)
// becomes a PNG that shows the cloud in its colours and the camera frustums.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {
struct Shares {
  double covered = 0, frustum = 0;
};
Shares measure(const cv::Mat& img) {
  Shares s;
  const cv::Vec3b bg(33, 28, 26);  // BGR of the default background
  long n = 0, yellow = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      if (std::abs(c[0] - bg[0]) + std::abs(c[1] - bg[1]) + std::abs(c[2] - bg[2]) < 24) continue;
      ++n;
      if (c[2] > 200 && c[1] > 150 && c[0] < 120) ++yellow;  // the frustums' amber
    }
  s.covered = static_cast<double>(n) / img.total();
  s.frustum = static_cast<double>(yellow) / img.total();
  return s;
}
// The share of the pixels within `band` pixels of the picture's edge that show something: a model
// framed whole leaves that band empty (but for a stray point or two).
double edgeShare(const cv::Mat& img, int band) {
  const cv::Vec3b bg(33, 28, 26);
  long n = 0, shown = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      if (x >= band && y >= band && x < img.cols - band && y < img.rows - band) continue;
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      ++n;
      shown += std::abs(c[0] - bg[0]) + std::abs(c[1] - bg[1]) + std::abs(c[2] - bg[2]) >= 24;
    }
  return static_cast<double>(shown) / std::max(1L, n);
}
}  // namespace

TEST(RenderOffscreen, TempleSparseModelWithoutDisplay) {
  PARALLAX_REQUIRE_DATASET(temple, "middlebury_temple_sparse_ring");
  TempDir dir("render");
  runAll(temple, dir / "p");
  std::string out;
  for (const std::string view : {"iso", "front", "camera:0"}) {
    const fs::path png = dir / ("temple_" + view.substr(0, 6) + ".png");
    ASSERT_EQ(runCommand("env -u DISPLAY " + cliPath() + " render " + (dir / "p").string() + " --out " + png.string() +
                             " --view " + view + " --size 800x600", &out), 0) << out;
    const cv::Mat img = cv::imread(png.string());
    ASSERT_EQ(img.cols, 800);
    ASSERT_EQ(img.rows, 600);
    const Shares s = measure(img);
    const double edge = edgeShare(img, 6);
    std::cout << "[ MEASURED ] view " << view << ": " << 100 * s.covered << " % covered, " << 100 * s.frustum << " % frustum, "
              << 100 * edge << " % of the edge band\n";
    EXPECT_GT(s.covered, 0.01) << view;
    // Framed whole: the model (and in the iso view the cameras) inside the picture.
    if (view != "camera:0") EXPECT_LT(edge, 0.002) << view;
    if (view == "iso") EXPECT_GT(s.frustum, 0.0005) << "camera frustums not visible";
  }
  // A .ply renders too; bad sources fail with a message naming them.
  ASSERT_EQ(runCommand("env -u DISPLAY " + cliPath() + " render " + (dir / "p" / "sparse" / "sparse.ply").string() +
                           " --out " + (dir / "ply.png").string(), &out), 0) << out;
  EXPECT_GT(measure(cv::imread((dir / "ply.png").string())).covered, 0.01);
  EXPECT_EQ(runCommand(cliPath() + " render " + (dir / "nothing").string() + " --out " + (dir / "x.png").string(), &out), 1);
  EXPECT_NE(out.find("nothing"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "x.png"));
  EXPECT_EQ(runCommand(cliPath() + " render " + (dir / "p").string() + " --view sideways --out " + (dir / "y.png").string(), &out), 1);
  EXPECT_NE(out.find("sideways"), std::string::npos) << out;
}

TEST(RenderOffscreen, TurntableFramesTurnAroundTheModel) {
  PARALLAX_REQUIRE_DATASET(temple, "middlebury_temple_sparse_ring");
  TempDir dir("turntable");
  runAll(temple, dir / "p");
  std::string out;
  ASSERT_EQ(runCommand("env -u DISPLAY " + cliPath() + " render " + (dir / "p").string() + " --out " + (dir / "spin.png").string() +
                           " --turntable 4 --size 320x240", &out), 0) << out;
  ASSERT_EQ(runCommand("env -u DISPLAY " + cliPath() + " render " + (dir / "p").string() + " --out " + (dir / "still.png").string() +
                           " --size 320x240", &out), 0) << out;
  std::vector<cv::Mat> frames;
  for (int f = 0; f < 4; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "spin_%03d.png", f);
    frames.push_back(cv::imread((dir / name).string()));
    ASSERT_FALSE(frames.back().empty()) << name;
    EXPECT_GT(measure(frames.back()).covered, 0.01) << name;
  }
  EXPECT_FALSE(fs::exists(dir / "spin_004.png"));
  auto difference = [](const cv::Mat& a, const cv::Mat& b) {
    double d = 0;
    for (int y = 0; y < a.rows; ++y)
      for (int x = 0; x < a.cols; ++x)
        for (int k = 0; k < 3; ++k) d += std::abs(a.at<cv::Vec3b>(y, x)[k] - b.at<cv::Vec3b>(y, x)[k]);
    return d / (3.0 * a.total());
  };
  // The first frame is the still view; each further one has turned (a quarter turn apart).
  const double still = difference(frames[0], cv::imread((dir / "still.png").string()));
  std::cout << "[ MEASURED ] turntable: frame 0 vs still " << still << ", frame 1 vs 0 " << difference(frames[1], frames[0])
            << " (mean absolute difference, 0-255)\n";
  EXPECT_LT(still, 0.5);
  for (int f = 1; f < 4; ++f) EXPECT_GT(difference(frames[f], frames[f - 1]), 2.0) << f;
}
