// Which way is up (geometry/upright.h): from the cameras' level rows and from the floor.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "geometry/upright.h"

using namespace parallax;

namespace {

double deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI; }

// A world-to-camera rotation looking from `centre` at `target`, its image rows level (z up).
Eigen::Matrix3d lookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // level
  const Eigen::Vector3d y = z.cross(x);                                      // image down
  Eigen::Matrix3d R;
  R.row(0) = x.transpose(), R.row(1) = y.transpose(), R.row(2) = z.transpose();
  return R;
}

struct Scene {
  std::vector<Eigen::Matrix3d> cams;
  std::vector<Eigen::Vector3d> points;
};

// `views` cameras over an arc of `arc` radians, pitched down at an object standing on a floor
// (z = 0, with `floor_points` points), the whole turned by `turn`.
Scene objectOnAFloor(int views, double arc, int floor_points, const Eigen::Matrix3d& turn, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Scene s;
  for (int i = 0; i < views; ++i) {
    const double a = arc * i / std::max(1, views - 1);
    const Eigen::Vector3d c(3 * std::cos(a), 3 * std::sin(a), 1.5 + 0.3 * u(rng));
    s.cams.push_back(lookAt(c, Eigen::Vector3d(0, 0, 0.4)) * turn.transpose());
  }
  for (int i = 0; i < floor_points; ++i) s.points.push_back(turn * Eigen::Vector3d(2 * u(rng), 2 * u(rng), 0.002 * u(rng)));
  for (int i = 0; i < 3 * floor_points + 200; ++i)  // the object: a box above the floor
    s.points.push_back(turn * Eigen::Vector3d(0.4 * u(rng), 0.4 * u(rng), 0.4 + 0.4 * u(rng)));
  return s;
}

const Eigen::Matrix3d kTurn = Eigen::AngleAxisd(1.3, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();

}  // namespace

TEST(Upright, ARingOfPitchedCamerasGivesUpThoughNoneLooksLevel) {
  const Scene s = objectOnAFloor(12, 2 * M_PI * 11 / 12, 0, kTurn);
  const UprightEstimate e = estimateUpright(s.cams, s.points);
  ASSERT_TRUE(e.found);
  EXPECT_EQ(e.method, "cameras");
  EXPECT_LT(deg(e.up, kTurn * Eigen::Vector3d::UnitZ()), 0.01);
  EXPECT_LT(deg(e.rotation * e.up, Eigen::Vector3d::UnitZ()), 1e-6);
  EXPECT_NEAR(e.rotation.determinant(), 1.0, 1e-9);  // a rotation, not a mirror
}

TEST(Upright, PhotosAllFacingOneWayStillGiveUp) {
  // Five photos of a facade from the same side, all looking the same way: the level rows pin one
  // direction only, the cameras' -y axes the rest.
  Scene s;
  for (int i = 0; i < 5; ++i) s.cams.push_back(lookAt(Eigen::Vector3d(i, -5, 1.6), Eigen::Vector3d(i, 0, 1.6)) * kTurn.transpose());
  const UprightEstimate e = estimateUpright(s.cams, s.points);
  ASSERT_TRUE(e.found);
  EXPECT_LT(deg(e.up, kTurn * Eigen::Vector3d::UnitZ()), 0.01);
}

TEST(Upright, TheFloorGivesUpWhereHandHeldPhotosAreTilted) {
  Scene s = objectOnAFloor(8, M_PI / 2, 2000, kTurn);
  // Hand-held: each photo rolled by up to 3 degrees.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> roll(-0.05, 0.05);
  for (auto& R : s.cams) R = Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  const UprightEstimate e = estimateUpright(s.cams, s.points);
  ASSERT_TRUE(e.floor);
  EXPECT_EQ(e.method, "floor");
  EXPECT_LT(deg(e.up, kTurn * Eigen::Vector3d::UnitZ()), 0.2);
  EXPECT_GT(e.floor_points, 1500u);
  // The floor lands at height 0 and the object above it.
  const Eigen::Vector3d top = e.rotation * (kTurn * Eigen::Vector3d(0, 0, 0.8) - e.origin);
  const Eigen::Vector3d floor = e.rotation * (kTurn * Eigen::Vector3d(1, 1, 0) - e.origin);
  EXPECT_NEAR(floor.z(), 0.0, 0.01);
  EXPECT_NEAR(top.z(), 0.8, 0.01);
}

TEST(Upright, AWallIsNotAFloorAndOneCameraIsNotEnough) {
  Scene s = objectOnAFloor(8, M_PI, 0, Eigen::Matrix3d::Identity());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 3000; ++i) s.points.push_back(Eigen::Vector3d(-1, 2 * u(rng), 1 + u(rng)));  // a wall
  const UprightEstimate e = estimateUpright(s.cams, s.points);
  EXPECT_FALSE(e.floor);
  EXPECT_LT(deg(e.up, Eigen::Vector3d::UnitZ()), 0.01);
  EXPECT_FALSE(estimateUpright({s.cams.front()}, s.points).found);
}
