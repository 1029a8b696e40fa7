#include <gtest/gtest.h>

#include "geometry/pose_estimation.h"
#include "geometry/triangulation.h"
#include "unit/synthetic.h"

using namespace parallax;
using namespace parallax::test;

namespace {
Matrix34d projection(const SynthView& v) {
  Matrix34d P;
  P.leftCols<3>() = v.R;
  P.col(3) = v.t;
  return P;
}
}  // namespace

TEST(Triangulation, MultiViewRecoversPointsUnderNoise) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.5 / 800);  // 0.5 px at f = 800
  std::vector<SynthView> views;
  for (int k = 0; k < 4; ++k) views.push_back(lookAt(Eigen::Vector3d(6 * std::cos(0.3 * k), 6 * std::sin(0.3 * k), 1), {0, 0, 0}));
  double max_err = 0;
  for (const auto& X : randomPoints(200, rng)) {
    std::vector<Matrix34d> P;
    std::vector<Eigen::Vector2d> x;
    for (const auto& v : views) {
      P.push_back(projection(v));
      x.push_back(projectNormalized(v, X) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    max_err = std::max(max_err, (triangulateMultiView(P, x) - X).norm());
  }
  EXPECT_LT(max_err, 0.03);  // scene extent 2, cameras 6 away
}

TEST(Triangulation, AngleAndDepth) {
  const SynthView v = lookAt({0, -5, 0}, {0, 0, 0});
  EXPECT_GT(pointDepth(projection(v), {0, 0, 0}), 4.9);
  EXPECT_LT(pointDepth(projection(v), {0, -10, 0}), 0);
  EXPECT_NEAR(triangulationAngle({1, 0, 0}, {0, 1, 0}, {0, 0, 0}), M_PI / 2, 1e-12);
}

TEST(RelativePose, EssentialMatrixWithOutliers) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.5 / 1000);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  const SynthView a = lookAt({0, -6, 0.5}, {0, 0, 0}), b = lookAt({2, -5.5, 0.8}, {0, 0, 0});
  std::vector<Eigen::Vector2d> x1, x2;
  for (const auto& X : randomPoints(300, rng)) {
    x1.push_back(projectNormalized(a, X) + Eigen::Vector2d(noise(rng), noise(rng)));
    x2.push_back(projectNormalized(b, X) + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  for (int i = 0; i < 60; ++i) {  // 17 % gross outliers
    x1.emplace_back(u(rng), u(rng));
    x2.emplace_back(u(rng), u(rng));
  }
  RelativePose pose;
  ASSERT_TRUE(estimateRelativePose(x1, x2, 2.0 / 1000, &pose));
  const Eigen::Matrix3d R_true = b.R * a.R.transpose();
  const Eigen::Vector3d t_true = (b.t - R_true * a.t).normalized();
  EXPECT_LT(rotationErrorDeg(pose.R, R_true), 0.3);
  EXPECT_GT(pose.t.normalized().dot(t_true), 0.995);
  EXPECT_GE(pose.num_inliers, 255);  // OpenCV's E threshold is tighter than the nominal pixel value
  int outliers_kept = 0;
  for (size_t i = 300; i < x1.size(); ++i) outliers_kept += pose.inlier[i];
  EXPECT_LE(outliers_kept, 6);
}

TEST(AbsolutePose, PnPWithOutliers) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.5 / 800);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  const SynthView v = lookAt({3, -4, 1.5}, {0, 0, 0});
  std::vector<Eigen::Vector3d> X = randomPoints(200, rng);
  std::vector<Eigen::Vector2d> x;
  for (const auto& p : X) x.push_back(projectNormalized(v, p) + Eigen::Vector2d(noise(rng), noise(rng)));
  for (int i = 0; i < 50; ++i) {
    X.push_back(randomPoints(1, rng)[0]);
    x.emplace_back(u(rng), u(rng));
  }
  AbsolutePose pose;
  ASSERT_TRUE(estimateAbsolutePose(X, x, 3.0 / 800, 1, &pose));
  EXPECT_LT(rotationErrorDeg(pose.q.toRotationMatrix(), v.R), 0.2);
  const Eigen::Vector3d C = -(pose.q.toRotationMatrix().transpose() * pose.t), C_true = -(v.R.transpose() * v.t);
  EXPECT_LT((C - C_true).norm(), 0.03);
  EXPECT_GE(pose.num_inliers, 190);
}

TEST(Similarity, UmeyamaRecoversTransform) {
  std::mt19937 rng(2);
  const auto src = randomPoints(20, rng);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(2.5 * R * p + Eigen::Vector3d(1, -2, 3));
  const Similarity s = estimateSimilarity(src, dst);
  EXPECT_NEAR(s.s, 2.5, 1e-9);
  EXPECT_LT(rotationErrorDeg(s.R, R), 1e-6);
  EXPECT_NEAR((s.t - Eigen::Vector3d(1, -2, 3)).norm(), 0, 1e-9);
}

TEST(SelfCalibration, FocalFromFundamentalMatrices) {
  // F = K^-T [t]x R K^-1 for a ring of views; the focal that makes K^T F K essential is the truth.
  const double f = 1500, cx = 320, cy = 240;
  Eigen::Matrix3d K;
  K << f, 0, cx, 0, f, cy, 0, 0, 1;
  std::vector<SynthView> views;
  for (int k = 0; k < 6; ++k) views.push_back(lookAt(Eigen::Vector3d(5 * std::cos(0.4 * k), 5 * std::sin(0.4 * k), 1 + 0.3 * k), {0, 0, 0}));
  std::vector<Eigen::Matrix3d> Fs;
  for (size_t i = 0; i + 1 < views.size(); ++i) {
    const Eigen::Matrix3d R = views[i + 1].R * views[i].R.transpose();
    const Eigen::Vector3d t = views[i + 1].t - R * views[i].t;
    Eigen::Matrix3d tx;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    Fs.push_back(K.inverse().transpose() * tx * R * K.inverse());
  }
  const double est = estimateFocalFromFundamentals(Fs, cx, cy, 200, 5000);
  EXPECT_NEAR(est, f, 0.01 * f);
}
