#include <gtest/gtest.h>

#include "geometry/pose_estimation.h"
#include "sfm/bundle_adjustment.h"
#include "unit/synthetic.h"

using namespace parallax;
using namespace parallax::test;

namespace {
// A ring of cameras around random points, observations with pixel noise, then perturbed.
Reconstruction makeScene(std::mt19937& rng, double noise_px, std::vector<SynthView>* truth, std::vector<Eigen::Vector3d>* points) {
  Reconstruction rec;
  Camera cam = Camera::makeRadial(800, 600, 700);
  cam.camera_id = 1;
  rec.cameras[1] = cam;
  std::normal_distribution<double> noise(0, noise_px);
  *points = randomPoints(300, rng);
  for (int k = 0; k < 8; ++k) {
    const double a = 0.35 * k;
    truth->push_back(lookAt(Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 1 + 0.2 * std::sin(3 * a)), {0, 0, 0}));
    Image img;
    img.image_id = k + 1;
    img.camera_id = 1;
    img.registered = true;
    img.q = Eigen::Quaterniond(truth->back().R);
    img.t = truth->back().t;
    for (const auto& X : *points) {
      const Eigen::Vector2d px = cam.project(projectNormalized(truth->back(), X));
      img.points2d.push_back(px + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    img.point3d_ids.assign(img.points2d.size(), -1);
    rec.images[img.image_id] = img;
  }
  for (size_t i = 0; i < points->size(); ++i) {
    std::vector<TrackElement> track;
    for (int k = 0; k < 8; ++k) track.push_back({k + 1, static_cast<int>(i)});
    rec.addPoint((*points)[i], track);
  }
  return rec;
}
}  // namespace

TEST(BundleAdjustment, RecoversPerturbedPosesPointsAndFocal) {
  std::mt19937 rng(11);
  std::vector<SynthView> truth;
  std::vector<Eigen::Vector3d> points;
  Reconstruction rec = makeScene(rng, 0.5, &truth, &points);
  std::normal_distribution<double> jitter(0, 0.02);
  for (auto& [id, p] : rec.points) p.xyz += Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng));
  for (auto& [id, img] : rec.images) {
    if (id <= 2) continue;  // the gauge images stay where they are
    img.t += Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng));
    img.q = (img.q * Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()))).normalized();
  }
  rec.cameras[1].params[0] = 680;  // 3 % focal error
  const double before = rec.meanReprojectionError();
  BundleOptions bo;
  bo.refine_distortion = false;
  const BundleSummary s = bundleAdjust(rec, bo);
  EXPECT_EQ(s.residuals, 8 * 300);
  const double after = rec.meanReprojectionError();
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after, 0.75);  // close to the 0.5 px noise level (mean of |2D gaussian| ~ 0.63 px)
  EXPECT_NEAR(rec.cameras[1].params[0], 700, 7);
  // Poses, after aligning the gauge by centres, within a small fraction of a degree.
  std::vector<Eigen::Vector3d> est, gt;
  for (int k = 0; k < 8; ++k) {
    est.push_back(rec.images.at(k + 1).center());
    gt.push_back(-(truth[k].R.transpose() * truth[k].t));
  }
  const Similarity sim = estimateSimilarity(est, gt);
  for (int k = 0; k < 8; ++k) {
    EXPECT_LT(rotationErrorDeg(rec.images.at(k + 1).R() * sim.R.transpose(), truth[k].R), 0.1);
    EXPECT_LT((sim.apply(est[k]) - gt[k]).norm(), 0.01);
  }
}

TEST(BundleAdjustment, RobustLossResistsOutlierObservations) {
  std::mt19937 rng(4);
  std::vector<SynthView> truth;
  std::vector<Eigen::Vector3d> points;
  Reconstruction rec = makeScene(rng, 0.3, &truth, &points);
  // Corrupt 5 % of observations by 30 px.
  std::uniform_int_distribution<int> pick(0, 299);
  for (int k = 0; k < 120; ++k) rec.images.at(1 + k % 8).points2d[pick(rng)] += Eigen::Vector2d(30, -30);
  BundleOptions bo;
  bo.refine_focal = bo.refine_distortion = false;
  bundleAdjust(rec, bo);
  double max_point_err = 0;
  for (const auto& [id, p] : rec.points) {
    const int i = p.track.front().point2d_idx;
    max_point_err = std::max(max_point_err, (p.xyz - points[i]).norm());
  }
  // Scale is fixed by the gauge (first two cameras), so points compare directly.
  EXPECT_LT(max_point_err, 0.05);
}
