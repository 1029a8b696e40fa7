// The global mapper's averaging steps on exact and on corrupted synthetic data: a ring of cameras
// looking at points in the middle.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "sfm/motion_averaging.h"

using namespace parallax;

namespace {
struct Ring {
  std::vector<Eigen::Matrix3d> R;  // world-to-camera
  std::vector<Eigen::Vector3d> C;
  std::vector<Eigen::Vector3d> X;
};
Ring ring(int n, int points, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Ring r;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    const Eigen::Vector3d c(4 * std::cos(a), 4 * std::sin(a), 1 + 0.3 * std::sin(3 * a));
    const Eigen::Vector3d z = (-c).normalized(), x = z.cross(Eigen::Vector3d::UnitZ()).normalized(), y = z.cross(x);
    Eigen::Matrix3d R;
    R.row(0) = x;
    R.row(1) = y;
    R.row(2) = z;
    r.R.push_back(R);
    r.C.push_back(c);
  }
  for (int k = 0; k < points; ++k) r.X.emplace_back(u(rng), u(rng), 0.5 * u(rng));
  return r;
}
double angleDeg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * 180 / M_PI; }
}  // namespace

TEST(MotionAveraging, RotationsFromExactAndFromCorruptedPairs) {
  const Ring r = ring(12, 0, 1);
  std::vector<RelativeRotation> pairs;
  for (int a = 0; a < 12; ++a)
    for (int d = 1; d <= 3; ++d) {
      const int b = (a + d) % 12;
      pairs.push_back({a, b, r.R[b] * r.R[a].transpose(), 100.0});
    }
  // Two pairs badly wrong (a mismatched pair's essential matrix): the rest must outvote them.
  pairs[5].R = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()).toRotationMatrix() * pairs[5].R;
  pairs[20].R = Eigen::AngleAxisd(-0.8, Eigen::Vector3d::UnitX()).toRotationMatrix() * pairs[20].R;
  const RotationAveragingResult res = averageRotations(pairs);
  ASSERT_EQ(res.rotations.size(), 12u);
  EXPECT_EQ(res.outlier_pairs, 2);
  // Up to one global rotation: compare relative rotations.
  double worst = 0;
  for (int a = 0; a < 12; ++a)
    for (int b = 0; b < 12; ++b)
      worst = std::max(worst, angleDeg((res.rotations.at(b) * res.rotations.at(a).transpose()) * (r.R[b] * r.R[a].transpose()).transpose()));
  EXPECT_LT(worst, 0.01);
}

TEST(MotionAveraging, PositionsFromPointsUpToScale) {
  const Ring r = ring(10, 200, 2);
  std::vector<RayObservation> rays;
  for (int i = 0; i < 10; ++i)
    for (int k = 0; k < 200; ++k) rays.push_back({i, k, (r.X[k] - r.C[i]).normalized(), 1.0});
  const Eigen::Vector3d dir = (r.C[1] - r.C[0]).normalized();
  PositionsResult p = positionsFromPoints(rays, 200, 0, 1, dir);
  ASSERT_EQ(p.centres.size(), 10u);
  const double scale = (r.C[1] - r.C[0]).norm();
  double worst = 0;
  for (int i = 0; i < 10; ++i) worst = std::max(worst, (scale * p.centres.at(i) + r.C[0] - r.C[i]).norm());
  EXPECT_LT(worst, 1e-6 * scale);
}
