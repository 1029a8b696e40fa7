#include "pipeline/stereo_project.h"

#include <map>

#include "base/atomic_file.h"
#include "base/error.h"
#include "io/model_io.h"
#include "pipeline/known_cameras_project.h"

namespace parallax {

namespace fs = std::filesystem;

StereoImportResult importStereoSequence(const Pipeline& pipeline, Project& project, const StereoSequence& seq, const Progress& progress) {
  if (fs::absolute(project.imageDir()).lexically_normal() != seq.left_dir) project.setImageDir(seq.left_dir);
  std::vector<KnownCamera> known;
  for (const auto& f : seq.frames) {
    KnownCamera k;
    k.name = f.left;
    k.camera.model = CameraModel::Pinhole;
    k.camera.width = seq.rig.width;
    k.camera.height = seq.rig.height;
    k.camera.params = {seq.rig.fx, seq.rig.fy, seq.rig.cx, seq.rig.cy};
    k.R = f.R;
    k.t = f.t;
    if (f.has_pose || seq.poses_from.empty()) known.push_back(k);
  }
  StereoImportResult r;
  r.frames = static_cast<int>(seq.frames.size());
  r.poses_from = seq.poses_from;
  // The rig description lands first: a project with stereo_rig.json is a stereo project.
  nlohmann::json j;
  j["format"] = 1;
  j["rig"] = seq.rig.toJson();
  j["right_dir"] = seq.right_dir.string();
  j["poses_from"] = seq.poses_from.empty() ? "sfm (scaled by the baseline)" : seq.poses_from;
  j["frames"] = nlohmann::json::array();
  for (const auto& f : seq.frames) j["frames"].push_back({{"left", f.left}, {"right", f.right}});
  writeTextAtomic(project.stereoRigPath(), j.dump(1) + "\n");
  const std::string source = seq.poses_from.empty() ? "stereo rig " + project.stereoRigPath().string() : seq.poses_from;
  const KnownCamerasResult k = importKnownCameras(pipeline, project, known, source, "stereo", progress, seq.poses_from.empty());
  if (seq.poses_from.empty()) project.stage("sfm").params["keep_intrinsics"] = true, project.save();
  r.posed = seq.poses_from.empty() ? 0 : k.matched;
  return r;
}

StereoSequence readStereoRigFile(const Project& project) {
  const fs::path path = project.stereoRigPath();
  const nlohmann::json j = readJsonFile(path, "is not valid JSON");
  StereoSequence s;
  try {
    s.rig = StereoRig::fromJson(j.at("rig"));
    s.right_dir = j.at("right_dir").get<std::string>();
    s.poses_from = j.value("poses_from", std::string());
    for (const auto& f : j.at("frames")) s.frames.push_back({f.at("left").get<std::string>(), f.at("right").get<std::string>()});
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string(), std::string("is incomplete (") + e.what() + ")");
  } catch (const Error& e) {
    throw Error(path.string(), e.what());
  }
  s.left_dir = project.imageDir();
  return s;
}

void setPosesFrom(StereoSequence& s, const Reconstruction& rec) {
  std::map<std::string, const Image*> by_name;
  for (const auto& [id, img] : rec.images)
    if (img.registered) by_name[img.name] = &img;
  for (auto& f : s.frames) {
    auto it = by_name.find(f.left);
    f.has_pose = it != by_name.end();
    if (f.has_pose) f.R = it->second->R(), f.t = it->second->t;
  }
}

}  // namespace parallax
