#pragma once
// Which way is up in a reconstruction, whose frame structure from motion chose arbitrarily.
//  - From the cameras: a photo taken upright has its image rows level, so every camera's x axis is
//    horizontal however the camera was pitched; up is the direction most nearly perpendicular to
//    all of them (the smallest eigenvector of their scatter), on the side of the cameras' -y axes.
//    Where the x axes leave two directions free (photos all facing the same way), up is the
//    cameras' mean -y axis within those two.
//  - From the floor: the largest plane of points, with a normal near the cameras' up, that nearly
//    every point lies above (the floor, the table). Where one is found it gives up (a floor is
//    level; hand-held photos are only roughly so).
#include <Eigen/Core>
#include <string>
#include <vector>

namespace parallax {

struct UprightEstimate {
  bool found = false;          // false: fewer than two cameras, nothing to go by
  std::string method;          // "cameras" or "floor"
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();         // the reconstruction's up
  Eigen::Vector3d cameras_up = Eigen::Vector3d::UnitZ();  // from the cameras alone
  // The reconstruction turned upright: +Z up, the cameras' mean viewing direction along +Y (they
  // look at the model's front, as Blender's front view does); the floor at z = 0 where one was
  // found. upright = rotation * (x - origin).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  bool floor = false;
  size_t floor_points = 0;      // points within the floor's tolerance
  double floor_angle_deg = 0;   // between the floor's normal and the cameras' up
};

// world_to_camera: the registered cameras' rotations; points: the model's points (sparse or dense).
UprightEstimate estimateUpright(const std::vector<Eigen::Matrix3d>& world_to_camera, const std::vector<Eigen::Vector3d>& points,
                                unsigned seed = 1);

}  // namespace parallax
