#include <gtest/gtest.h>

#include "camera/camera.h"

using namespace parallax;

TEST(Camera, RadialProjectUnprojectRoundTrip) {
  Camera c = Camera::makeRadial(1000, 800, 900);
  c.params[3] = -0.12;
  c.params[4] = 0.03;
  for (double x = -0.5; x <= 0.5; x += 0.1)
    for (double y = -0.4; y <= 0.4; y += 0.1) {
      const Eigen::Vector2d n(x, y);
      const Eigen::Vector2d px = c.project(n);
      EXPECT_NEAR((c.unproject(px) - n).norm(), 0.0, 1e-9);
    }
  // Principal point in OpenCV convention: the image centre is (w/2 - 0.5, h/2 - 0.5).
  EXPECT_DOUBLE_EQ(c.cx(), 499.5);
  EXPECT_DOUBLE_EQ(c.cy(), 399.5);
}

TEST(Camera, ModelNamesAndParamCounts) {
  EXPECT_EQ(cameraModelFromName("RADIAL"), CameraModel::Radial);
  EXPECT_EQ(cameraModelParamCount(CameraModel::OpenCV), 8);
  EXPECT_THROW(cameraModelFromName("FISHEYE_X"), std::exception);
  Camera p;
  p.model = CameraModel::Pinhole;
  p.params = {800, 810, 320, 240};
  const Camera r = p.asRadial();
  EXPECT_EQ(r.model, CameraModel::Radial);
  EXPECT_DOUBLE_EQ(r.params[0], 805);
}
