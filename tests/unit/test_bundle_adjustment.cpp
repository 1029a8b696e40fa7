#include <gtest/gtest.h>

#include <cstring>

#include "geometry/pose_estimation.h"
#include "sfm/bundle_adjustment.h"
#include "sfm/reprojection_cost.h"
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

// The hand-written derivatives of the reprojection residual against central differences, at a
// general rotation and at one too small for the closed forms; the residual against Camera::project.
TEST(ReprojectionCost, AnalyticJacobiansMatchFiniteDifferences) {
  const double cam[5] = {900, 310, 245, -0.12, 0.03};
  const double X[3] = {0.3, -0.2, 4.1};
  for (const double scale : {1.0, 1e-9}) {
    const double pose[6] = {0.4 * scale, -0.7 * scale, 0.25 * scale, 0.1, -0.05, 0.3};
    double res[2], Jp[12], Jx[6], Jc[10];
    reprojectionResidual(pose, X, cam, 100, 200, res, Jp, Jx, Jc);
    // Residual = Camera::project(normalised point) - observation.
    Camera c = Camera::makeRadial(640, 480, cam[0]);
    c.params.assign(cam, cam + 5);
    const Eigen::Vector3d w(pose[0], pose[1], pose[2]);
    const Eigen::Matrix3d R = w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d p = R * Eigen::Vector3d(X[0], X[1], X[2]) + Eigen::Vector3d(pose[3], pose[4], pose[5]);
    const Eigen::Vector2d px = c.project(p.head<2>() / p.z());
    EXPECT_NEAR(res[0], px.x() - 100, 1e-9);
    EXPECT_NEAR(res[1], px.y() - 200, 1e-9);
    auto check = [&](const double* base, int n, const double* J, int which) {
      for (int k = 0; k < n; ++k) {
        double a[6], b[6], ra[2], rb[2];
        std::copy(base, base + n, a);
        std::copy(base, base + n, b);
        const double h = 1e-6 * std::max(1.0, std::abs(base[k]));
        a[k] += h;
        b[k] -= h;
        const double* Pa[3] = {pose, X, cam};
        const double* Pb[3] = {pose, X, cam};
        Pa[which] = a;
        Pb[which] = b;
        reprojectionResidual(Pa[0], Pa[1], Pa[2], 100, 200, ra, nullptr, nullptr, nullptr);
        reprojectionResidual(Pb[0], Pb[1], Pb[2], 100, 200, rb, nullptr, nullptr, nullptr);
        for (int r = 0; r < 2; ++r) {
          const double fd = (ra[r] - rb[r]) / (2 * h);
          EXPECT_NEAR(J[r * n + k], fd, 1e-4 * std::max(1.0, std::abs(fd))) << "block " << which << " param " << k << " row " << r;
        }
      }
    };
    check(pose, 6, Jp, 0);
    check(X, 3, Jx, 1);
    check(cam, 5, Jc, 2);
    // The held-view form (rotation computed once) gives the same residual and point Jacobian.
    double Rm[9], res_fixed[2], Jx_fixed[6];
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R_map(Rm);
    R_map = R;
    pointResidual(Rm, pose + 3, X, cam, 100, 200, res_fixed, Jx_fixed);
    for (int r = 0; r < 2; ++r) EXPECT_NEAR(res_fixed[r], res[r], 1e-9);
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(Jx_fixed[k], Jx[k], 1e-9 * std::max(1.0, std::abs(Jx[k])));
  }
}

// A view's rotation kept between its residuals gives the same bits as computing it each time, and
// follows the pose when the pose moves (as between Ceres's trial steps), the small-angle form included.
TEST(ReprojectionCost, SharedRotationGivesTheSameBits) {
  const double cam[5] = {900, 310, 245, -0.12, 0.03};
  const double X[2][3] = {{0.3, -0.2, 4.1}, {-0.5, 0.4, 3.2}};
  PoseRotationCache cache;
  int compared = 0;
  for (const double scale : {1.0, 1.0001, 1e-9, 1.0}) {
    const double pose[6] = {0.4 * scale, -0.7 * scale, 0.25 * scale, 0.1, -0.05, 0.3};
    for (const auto& x : X) {
      double res[2], Jp[12], Jx[6], Jc[10], res_c[2], Jp_c[12], Jx_c[6], Jc_c[10];
      reprojectionResidual(pose, x, cam, 100, 200, res, Jp, Jx, Jc);
      reprojectionResidual(pose, x, cam, 100, 200, res_c, Jp_c, Jx_c, Jc_c, &cache);
      EXPECT_EQ(0, std::memcmp(res, res_c, sizeof res));
      EXPECT_EQ(0, std::memcmp(Jp, Jp_c, sizeof Jp));
      EXPECT_EQ(0, std::memcmp(Jx, Jx_c, sizeof Jx));
      EXPECT_EQ(0, std::memcmp(Jc, Jc_c, sizeof Jc));
      ++compared;
    }
    EXPECT_EQ(cache.w[0], pose[0]);
  }
  EXPECT_EQ(compared, 8);
}
