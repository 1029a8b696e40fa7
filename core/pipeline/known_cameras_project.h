#pragma once
// A project whose cameras are given (a calibrated rig, a benchmark's ground truth): the photos are
// imported as usual, the given cameras become sparse/ (no 3D points), and features, match and sfm
// are marked "provided", so the next stage (dense) runs on the given cameras and `run` never
// replaces them.
#include <filesystem>
#include <string>

#include "io/known_cameras.h"
#include "pipeline/pipeline.h"

namespace parallax {

struct KnownCamerasResult {
  int matched = 0;                         // photos that got a camera
  std::vector<std::string> without_camera; // photos with no camera in the file
  std::vector<std::string> without_photo;  // cameras with no photo
};

// Creates the project when it does not exist. Throws Error naming the cameras file when it does
// not match the photos (no name in common, or a camera whose image size differs from its photo).
// intrinsics_only: only the intrinsics are taken (known_intrinsics.json), features, match and sfm
// run as usual and sfm keeps them fixed (sfm.keep_intrinsics); the poses in the file are ignored.
KnownCamerasResult importKnownCameras(const Pipeline& pipeline, Project& project, const std::filesystem::path& cameras,
                                      const std::string& format, const Progress& progress, bool intrinsics_only = false);
// The same with the cameras already read; source names them in messages (a file or folder).
KnownCamerasResult importKnownCameras(const Pipeline& pipeline, Project& project, const std::vector<KnownCamera>& known,
                                      const std::string& source, const std::string& format, const Progress& progress,
                                      bool intrinsics_only = false);

}  // namespace parallax
