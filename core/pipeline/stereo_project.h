#pragma once
// A project made from a stereo sequence (parallax-cli import-stereo): the left photos are the
// project's photos, stereo_rig.json keeps the rig, the right photos' folder and the frame pairs.
// With poses (KITTI poses.txt or a COLMAP text model), the left cameras become sparse/ and
// features, match and sfm are "provided"; without, sfm finds the poses from the left photos with
// the rig's intrinsics fixed, and stereo-rig scales them by the known baseline. stereo-rig then
// makes the dense cloud in place of dense.
#include <filesystem>
#include <string>

#include "pipeline/pipeline.h"
#include "scene/reconstruction.h"
#include "stereo/stereo_rig.h"

namespace parallax {

struct StereoImportResult {
  int frames = 0;
  int posed = 0;          // frames with a given pose (0: sfm finds them)
  std::string poses_from;
};

// Checks the whole sequence first (readStereoSequence), then writes the project. Throws Error.
StereoImportResult importStereoSequence(const Pipeline& pipeline, Project& project, const StereoSequence& seq, const Progress& progress);

// The project's sequence from stereo_rig.json: the rig, the folders and the frames, without poses.
// Throws Error naming the file.
StereoSequence readStereoRigFile(const Project& project);
// Poses from a model of the left photos (sparse/): frames whose left photo is not registered have none.
void setPosesFrom(StereoSequence& sequence, const Reconstruction& model);

}  // namespace parallax
