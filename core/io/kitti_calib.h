#pragma once
// A calibrated, rectified stereo rig as KITTI describes one: calib.txt's two projection matrices
// and poses.txt's camera poses. In io so that the known-cameras reader and the stereo rig share it.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace parallax {

struct StereoRig {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // rectified left camera (the right one shares it)
  double baseline = 0;                     // metres (or scene units), right camera at x = +baseline
  int width = 0, height = 0;
  nlohmann::json toJson() const;
  static StereoRig fromJson(const nlohmann::json& j);  // throws Error
};

// calib.txt: two 3x4 row-major matrices, P0 then P1, each on a line of its own, with or without a
// "P0:" label (more lines, e.g. P2 and P3, are ignored). Throws Error naming the file: no P1,
// matrices that are not a rectified pair (different intrinsics, vertical offset, no baseline).
StereoRig readKittiCalib(const std::filesystem::path& calib);

// poses.txt: per line a 3x4 [R|t] from the frame's left camera to the world (the first frame's).
// Returned world -> camera. Throws Error naming the file and line.
std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> readKittiPoses(const std::filesystem::path& poses);

}  // namespace parallax
