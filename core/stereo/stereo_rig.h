#pragma once
// A calibrated, rectified stereo rig moving through a scene: the two projection matrices (KITTI's
// calib.txt P0 and P1), one left and one right photo per frame, and a pose per frame when known
// (KITTI poses.txt, or a COLMAP text model of the left photos).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "io/kitti_calib.h"

namespace parallax {

struct StereoFrame {
  std::string left, right;  // file names inside the left and right folders
  bool has_pose = false;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world -> left camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre() const { return -R.transpose() * t; }
};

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
