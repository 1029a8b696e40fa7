#include "pipeline/known_cameras_project.h"

#include <random>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "io/known_cameras.h"
#include "io/model_io.h"

namespace parallax {

namespace fs = std::filesystem;

KnownCamerasResult importKnownCameras(const Pipeline& pipeline, Project& project, const fs::path& cameras_path,
                                      const std::string& format, const Progress& progress, bool intrinsics_only) {
  return importKnownCameras(pipeline, project, readKnownCameras(cameras_path, format), fs::absolute(cameras_path).string(), format,
                            progress, intrinsics_only);
}

KnownCamerasResult importKnownCameras(const Pipeline& pipeline, Project& project, const std::vector<KnownCamera>& known,
                                      const std::string& source, const std::string& format, const Progress& progress,
                                      bool intrinsics_only) {
  const fs::path cameras_path = source;
  if (format == "intrinsics" && !intrinsics_only)
    throw Error(cameras_path.string(), "holds intrinsics only, no poses: import it with --intrinsics-only");
  pipeline.runStage(project, "import", {}, progress.sub(0, 0.9));
  // The import stage guesses focal lengths for photos without EXIF; here the given cameras decide.
  logInfo("cameras: intrinsics", intrinsics_only ? "" : " and poses", " come from ", cameras_path.string(),
          " (any focal-length guess of the import above is not used)");
  std::map<std::string, const KnownCamera*> by_name;
  for (const auto& k : known) by_name[fs::path(k.name).filename().string()] = &k;
  KnownCamerasResult result;
  Reconstruction rec;
  std::string fingerprint_text = format + "|" + source;
  for (const auto& im : project.images) {
    if (!im.usable()) continue;
    auto it = by_name.find(fs::path(im.name).filename().string());
    if (it == by_name.end()) {
      result.without_camera.push_back(im.name);
      continue;
    }
    Camera cam = it->second->camera;
    if (cam.width == 0) { cam.width = im.width; cam.height = im.height; }
    if (cam.width != im.width || cam.height != im.height)
      throw Error(cameras_path.string(), "the camera of " + im.name + " is " + std::to_string(cam.width) + "x" +
                                             std::to_string(cam.height) + " but the photo is " + std::to_string(im.width) +
                                             "x" + std::to_string(im.height));
    cam.camera_id = im.image_id;
    rec.cameras[im.image_id] = cam;
    Image img;
    img.image_id = im.image_id;
    img.camera_id = im.image_id;
    img.name = im.name;
    img.q = Eigen::Quaterniond(it->second->R);
    img.t = it->second->t;
    img.registered = true;
    rec.images[im.image_id] = img;
    for (double p : cam.params) fingerprint_text += "|" + std::to_string(p);
    for (int k = 0; k < 4; ++k) fingerprint_text += "|" + std::to_string(img.q.coeffs()[k]);
    ++result.matched;
    by_name.erase(it);
  }
  for (const auto& [name, k] : by_name) result.without_photo.push_back(name);
  // A calibration the user wrote names photos that must be there (a data set's files may cover more frames).
  if (format == "intrinsics" && !result.without_photo.empty())
    throw Error(cameras_path.string(), "names " + std::to_string(result.without_photo.size()) + " photo(s) not in " +
                                           project.imageDir().string() + ", e.g. " + result.without_photo.front());
  if (result.matched < 2)
    throw Error(cameras_path.string(), "the cameras do not match the photos in " + project.imageDir().string() + ": " +
                                           std::to_string(result.matched) + " of " + std::to_string(known.size()) +
                                           " camera names are photos there (at least 2 are needed)");
  for (const auto& n : result.without_camera) logWarn(n, ": no camera for this photo in ", cameras_path.string(), "; it is left out");
  if (intrinsics_only) {
    if (!result.without_camera.empty())
      throw Error(cameras_path.string(), "has no intrinsics for " + std::to_string(result.without_camera.size()) +
                                             " photo(s), e.g. " + result.without_camera.front());
    std::map<std::string, Camera> intrinsics;
    for (const auto& [id, img] : rec.images) intrinsics[img.name] = rec.cameras.at(id);
    writeKnownIntrinsics(project.knownIntrinsicsPath(), intrinsics);
    for (const char* stage : {"features", "match", "sfm"}) {
      StageRecord& r = project.stage(stage);
      if (r.status == "provided") r = StageRecord();
    }
    project.stage("sfm").params["keep_intrinsics"] = true;
    project.save();
    progress.report(1.0, std::to_string(result.matched) + " known intrinsics");
    return result;
  }

  // sparse/ is assembled beside the old one and swapped in whole.
  const fs::path tmp = project.dir() / (".sparse.tmp-" + std::to_string(std::random_device{}()));
  nlohmann::json summary;
  summary["provided"] = "known cameras (" + format + ") from " + source;
  summary["registered"] = result.matched;
  summary["images"] = project.usableImages();
  summary["points"] = 0;
  summary["unregistered"] = result.without_camera;
  try {
    writeColmapText(rec, tmp);
    writePointsPly(rec, tmp / "sparse.ply");
    writeTextAtomic(tmp / "summary.json", summary.dump(2) + "\n");
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  swapInDirectory(tmp, project.sparseDir());

  const std::string fp = hexHash(fnv1a(fingerprint_text));
  for (const char* stage : {"features", "match", "sfm"}) {
    StageRecord& r = project.stage(stage);
    r.status = "provided";
    r.fingerprint = fp;
    r.seconds = 0;
    r.summary = summary;
    r.used_params = nlohmann::json::object();
  }
  // Stages after sfm must see the new cameras.
  for (auto& [name, r] : project.stages)
    if (name != "import" && r.status == "done") r.status = "stale";
  project.save();
  progress.report(1.0, std::to_string(result.matched) + " known cameras");
  return result;
}

}  // namespace parallax
