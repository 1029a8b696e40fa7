#pragma once
// Calibrated cameras given with a data set (no SfM needed): intrinsics and pose per image file name.
// Formats: colmap (a COLMAP text model folder), middlebury (*_par.txt: name K R t), strecha (folder
// of <image>.camera files), robovision (the images folder with intrinsics_cameraNN.txt (HALCON) and
// extrinsics_cameraNN.txt), kitti (a KITTI odometry folder: calib.txt's P0 and poses.txt, images
// NNNNNN.png). Pixel convention: OpenCV's (top-left pixel centre at 0, 0).
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "camera/camera.h"

namespace parallax {

struct KnownCamera {
  std::string name;       // image file name
  Camera camera;          // width/height 0 when the format does not say (taken from the image)
  Eigen::Matrix3d R;      // world -> camera
  Eigen::Vector3d t;
};

// Throws Error naming the file and the problem.
std::vector<KnownCamera> readKnownCameras(const std::filesystem::path& path, const std::string& format);

// Intrinsics by image file name, as JSON ({"name": {"model", "width", "height", "params"}}), atomically.
void writeKnownIntrinsics(const std::filesystem::path& path, const std::map<std::string, Camera>& cameras);
std::map<std::string, Camera> readKnownIntrinsics(const std::filesystem::path& path);

}  // namespace parallax
