#include <gtest/gtest.h>

#include <fstream>

#include "eval/pose_eval.h"
#include "support/test_support.h"
#include "unit/synthetic.h"

using namespace parallax;
using namespace parallax::test;

// A model that is the ground truth seen through a similarity (scale, rotation, shift) must score
// zero error; perturbing one camera by a known rotation must show exactly that rotation.
TEST(PoseEval, KittiGroundTruthAndSimilarityInvariance) {
  TempDir dir("eval");
  std::vector<SynthView> views;
  std::ofstream poses(dir / "poses.txt");
  poses.precision(17);
  // A curving path (centres far from collinear, or the alignment's roll about the path is loose).
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d C(3.0 * std::sin(0.5 * i), 0.8 * std::cos(0.9 * i), 2.0 * i);
    const SynthView v = lookAt(C, C + Eigen::Vector3d(1, 0.2, 10));
    views.push_back(v);
    const Eigen::Matrix3d Rcw = v.R.transpose();  // camera -> world
    for (int r = 0; r < 3; ++r) poses << Rcw(r, 0) << " " << Rcw(r, 1) << " " << Rcw(r, 2) << " " << C(r) << (r < 2 ? " " : "\n");
  }
  poses.close();
  const GroundTruth gt = readGroundTruth(dir / "poses.txt", "kitti");
  ASSERT_EQ(gt.size(), 6u);
  // The estimate lives in another frame: X_est = s R X_gt + t.
  const double s = 0.37;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, 1, 0.3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(4, -2, 7);
  Reconstruction rec;
  rec.cameras[1] = Camera::makeRadial(100, 100, 100);
  for (int i = 0; i < 6; ++i) {
    Image img;
    img.image_id = i + 1;
    img.camera_id = 1;
    char name[32];
    std::snprintf(name, sizeof(name), "image_l/%06d.png", i);
    img.name = name;
    img.registered = true;
    const Eigen::Matrix3d Rw = views[i].R * R.transpose();
    const Eigen::Vector3d C = s * R * (-(views[i].R.transpose() * views[i].t)) + t;
    img.q = Eigen::Quaterniond(Rw);
    img.t = -Rw * C;
    rec.images[img.image_id] = img;
  }
  PoseEvaluation ev = evaluatePoses(rec, gt);
  EXPECT_EQ(ev.registered, 6);
  EXPECT_LT(ev.rotation_max_deg, 1e-6);
  EXPECT_LT(ev.centre_rms, 1e-9);
  // Turn camera 3 by 0.5 degrees about its own axis: exactly that shows up, for that camera.
  Image& c3 = rec.images.at(3);
  const Eigen::Vector3d C3 = c3.center();
  c3.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitY())) * c3.q;
  c3.t = -(c3.R() * C3);
  ev = evaluatePoses(rec, gt);
  EXPECT_NEAR(ev.rotation_max_deg, 0.5, 1e-6);
  EXPECT_NEAR(ev.rows[2].rotation_deg, 0.5, 1e-6);
  EXPECT_LT(ev.rows[1].rotation_deg, 1e-6);
  EXPECT_GT(ev.extent, 0);
  EXPECT_THROW(readGroundTruth(dir / "poses.txt", "bogus"), std::exception);
}
