#pragma once
// A calibrated, rectified stereo rig moving through a scene: the two projection matrices (KITTI's
// calib.txt P0 and P1), one left and one right photo per frame, and a pose per frame when known
// (KITTI poses.txt, or a COLMAP text model of the left photos).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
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

struct StereoFrame {
  std::string left, right;  // file names inside the left and right folders
  bool has_pose = false;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world -> left camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre() const { return -R.transpose() * t; }
};

// calib.txt: two 3x4 row-major matrices, P0 then P1, each on a line of its own, with or without a
// "P0:" label (more lines, e.g. P2 and P3, are ignored). Throws Error naming the file: no P1,
// matrices that are not a rectified pair (different intrinsics, vertical offset, no baseline).
StereoRig readKittiCalib(const std::filesystem::path& calib);

// poses.txt: per line a 3x4 [R|t] from the frame's left camera to the world (the first frame's).
// Returned world -> camera. Throws Error naming the file and line.
std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> readKittiPoses(const std::filesystem::path& poses);

// The photos of a folder the import stage takes (isImageExtension), sorted by name.
std::vector<std::string> listPhotos(const std::filesystem::path& dir);

struct StereoSequence {
  StereoRig rig;
  std::filesystem::path left_dir, right_dir;
  std::vector<StereoFrame> frames;
  std::string poses_from;  // "kitti <file>", "colmap <folder>" or "" (to be estimated by sfm)
};

// Reads and checks a whole sequence: left and right photos pair up by name (else by order when
// every name differs), every photo has the calibrated size, the poses (when given: a poses.txt file
// or a COLMAP text model folder) number the frames. Throws Error naming the file and the problem.
StereoSequence readStereoSequence(const std::filesystem::path& left_dir, const std::filesystem::path& right_dir,
                                  const std::filesystem::path& calib, const std::filesystem::path& poses);

// Frames far enough from the last keyframe (camera centre moved at least min_motion, or the view
// turned at least min_turn_deg) become keyframes; the first frame always is. Frames without a pose
// are left out. Indices into frames, in order.
std::vector<int> chooseKeyframes(const std::vector<StereoFrame>& frames, double min_motion, double min_turn_deg);

}  // namespace parallax
