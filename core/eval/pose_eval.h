#pragma once
// Comparing estimated camera poses with ground truth: similarity alignment on camera centres, then
// rotation error (deg) and centre error (GT units and % of the scene extent, the mean distance of
// the ground-truth centres from their centroid).
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scene/reconstruction.h"

namespace parallax {

struct GtPose {
  Eigen::Matrix3d R;  // world-to-camera
  Eigen::Vector3d C;  // centre in world
};
using GroundTruth = std::map<std::string, GtPose>;  // by image file name (no folder)

// format: middlebury (templeSR_par.txt), strecha (folder of *.camera), robovision (folder with
// extrinsics_cameraNN.txt), kitti (poses.txt; names
// 000000.png ...), colmap (folder with images.txt).
GroundTruth readGroundTruth(const std::filesystem::path& path, const std::string& format);

struct PoseErrorRow {
  std::string name;
  bool registered = false;
  double rotation_deg = 0, centre_error = 0;
};

struct PoseEvaluation {
  std::vector<PoseErrorRow> rows;
  int gt_images = 0, registered = 0;
  double extent = 0;
  double rotation_mean_deg = 0, rotation_max_deg = 0, rotation_median_deg = 0;
  double centre_rms = 0, centre_rms_percent = 0, centre_max = 0;
  nlohmann::json toJson() const;
};

PoseEvaluation evaluatePoses(const Reconstruction& rec, const GroundTruth& gt);

// The angle of a rotation matrix, in degrees (stable near zero).
double rotationAngleDeg(const Eigen::Matrix3d& R);

}  // namespace parallax
