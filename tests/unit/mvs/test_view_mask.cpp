// The region of interest seen from a view: its silhouette and its depths (mvs/view_mask.h).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "mvs/view_mask.h"

namespace parallax {
namespace {

// A 200 x 100 camera at the origin looking down +z, focal 100 px.
DenseView testView() {
  DenseView v;
  v.name = "v";
  v.width = 200;
  v.height = 100;
  v.K << 100, 0, 99.5, 0, 100, 49.5, 0, 0, 1;
  return v;
}

TEST(ViewMask, TheSilhouetteIsTheBoxsProjection) {
  OrientedBox box;
  box.centre = Eigen::Vector3d(0, 0, 10);
  box.size = Eigen::Vector3d(2, 2, 2);  // at depth 9 its near face spans 200/9 px
  const cv::Mat m = boxSilhouette(testView(), box, 0);
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.at<uint8_t>(49, 99), 255);
  EXPECT_EQ(m.at<uint8_t>(49, 99 + 10), 255);  // inside the near face's 11 px half width
  EXPECT_EQ(m.at<uint8_t>(49, 99 + 13), 0);
  EXPECT_EQ(m.at<uint8_t>(5, 5), 0);
  const double share = static_cast<double>(cv::countNonZero(m)) / m.total();
  EXPECT_GT(share, 22.0 * 22.0 / 20000 * 0.8);
  EXPECT_LT(share, 24.0 * 24.0 / 20000 * 1.2);
  // Grown by a margin.
  EXPECT_EQ(boxSilhouette(testView(), box, 3).at<uint8_t>(49, 99 + 13), 255);
  // A box around the camera reaches behind it: no silhouette, every pixel may see it.
  box.centre = Eigen::Vector3d(0, 0, 0.5);
  EXPECT_TRUE(boxSilhouette(testView(), box, 0).empty());
}

TEST(ViewMask, TheDepthRangeIsNarrowedToTheBox) {
  OrientedBox box;
  box.centre = Eigen::Vector3d(0, 0, 10);
  box.size = Eigen::Vector3d(2, 2, 2);
  double lo = 1, hi = 100;
  ASSERT_TRUE(clipDepthRangeToBox(testView(), box, &lo, &hi));
  EXPECT_NEAR(lo, 9 - 0.04, 1e-9);
  EXPECT_NEAR(hi, 11 + 0.04, 1e-9);
  // A range that already lies inside the box's stays as it was.
  lo = 9.5, hi = 10.5;
  ASSERT_TRUE(clipDepthRangeToBox(testView(), box, &lo, &hi));
  EXPECT_EQ(lo, 9.5);
  EXPECT_EQ(hi, 10.5);
  // Behind the camera, beyond the range, or beside the photo: the view does not see the box.
  lo = 1, hi = 100;
  box.centre = Eigen::Vector3d(0, 0, -10);
  EXPECT_FALSE(clipDepthRangeToBox(testView(), box, &lo, &hi));
  box.centre = Eigen::Vector3d(0, 0, 200);
  EXPECT_FALSE(clipDepthRangeToBox(testView(), box, &lo, &hi));
  box.centre = Eigen::Vector3d(30, 0, 10);
  EXPECT_FALSE(clipDepthRangeToBox(testView(), box, &lo, &hi));
}

}  // namespace
}  // namespace parallax
