#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "eval/synthetic_scene.h"
#include "features/feature_extractor.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {
cv::Mat sampleImage(const TempDir& dir) {
  SampleOptions opt;
  opt.views = 3;
  opt.width = 480;
  opt.height = 360;
  opt.focal = 465;
  opt.supersample = 1;
  writeSyntheticSample(dir.path(), opt, Progress());
  return cv::imread((dir / "images" / "view_000.png").string());
}

void expectSane(const ImageFeatures& f, const cv::Mat& img, int min_count, int max_count) {
  EXPECT_GE(static_cast<int>(f.keypoints.size()), min_count);
  EXPECT_LE(static_cast<int>(f.keypoints.size()), max_count);
  EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
  EXPECT_EQ(f.descriptors.cols, 128);
  for (const auto& k : f.keypoints) {
    EXPECT_GE(k.x, -0.5f);
    EXPECT_GE(k.y, -0.5f);
    EXPECT_LE(k.x, img.cols - 0.5f);
    EXPECT_LE(k.y, img.rows - 0.5f);
  }
}
}  // namespace

TEST(Features, SiftAsiftAkazeOnTexturedImage) {
  TempDir dir("feat");
  const cv::Mat img = sampleImage(dir);
  ASSERT_FALSE(img.empty());
  FeatureOptions o;
  o.max_features = 1500;
  const ImageFeatures sift = extractFeatures(img, o);
  expectSane(sift, img, 800, 1500);
  // RootSIFT rows are unit vectors scaled by 512 (Hellinger): their L2 norm is about 512.
  double norm = 0;
  for (int k = 0; k < 128; ++k) norm += std::pow(sift.descriptors.at<uint8_t>(0, k), 2);
  EXPECT_NEAR(std::sqrt(norm), 512, 30);
  o.type = FeatureType::Asift;
  expectSane(extractFeatures(img, o), img, 800, 1500);
  o.type = FeatureType::Akaze;
  expectSane(extractFeatures(img, o), img, 200, 1500);
}

TEST(Features, DownscaledDetectionReportsFullResolutionCoordinates) {
  TempDir dir("featscale");
  const cv::Mat img = sampleImage(dir);
  FeatureOptions full, half;
  full.max_features = half.max_features = 800;
  half.max_image_size = img.cols / 2;
  const ImageFeatures a = extractFeatures(img, full), b = extractFeatures(img, half);
  expectSane(b, img, 200, 800);
  // Coordinates must span the full image, not its downscaled copy.
  float max_x = 0;
  for (const auto& k : b.keypoints) max_x = std::max(max_x, k.x);
  EXPECT_GT(max_x, 0.75f * img.cols);
  EXPECT_GT(a.keypoints.size(), 0u);
}
