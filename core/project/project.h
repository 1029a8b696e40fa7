#pragma once
// The project document: a folder with project.json (format version, images, preset, per-stage
// parameter overrides, status and fingerprints) and the artifacts the stages write beside it.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace parallax {

constexpr int kProjectFormatVersion = 1;

struct ProjectImage {
  std::string name;       // file name inside the image folder
  int image_id = -1;      // database id; -1 when the image is unusable
  int camera_id = -1;
  int width = 0, height = 0;
  double focal_px = 0;
  std::string focal_source;
  std::string camera_model_name;  // EXIF make + model
  std::string problem;    // why the image is unusable (empty when fine)
  std::string mask;       // the user's mask of the photo (io/photo_masks.h), absolute; empty: none
  bool usable() const { return problem.empty(); }
};

struct StageRecord {
  std::string status = "never";  // never | done | stale | provided (given by the user, e.g. known cameras: never run)
  std::string fingerprint;
  double seconds = 0;
  nlohmann::json params = nlohmann::json::object();       // user overrides (what GUI/CLI set)
  nlohmann::json used_params = nlohmann::json::object();  // the full set used by the last run
  nlohmann::json summary = nlohmann::json::object();
  // What the last success left behind: project-relative path -> FileDigest (size, time, hash).
  nlohmann::json outputs = nlohmann::json::object();
  // A token the stage also wrote into the database, in the same transaction as its data: a
  // mismatch means the database was rewritten after this record (an interrupted later run).
  std::string stamp;
};

class Project {
 public:
  static Project create(const std::filesystem::path& dir, const std::filesystem::path& image_dir);
  static Project open(const std::filesystem::path& dir);  // throws Error naming the file
  // Keys of project.json this version does not know (a hand edit, a newer tool); kept on save.
  std::vector<std::string> unknownKeys() const;
  static bool exists(const std::filesystem::path& dir);

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path imageDir() const;  // absolute
  void setImageDir(const std::filesystem::path& d);
  std::filesystem::path databasePath() const { return dir_ / "database.db"; }
  std::filesystem::path sparseDir() const { return dir_ / "sparse"; }
  std::filesystem::path denseDir() const { return dir_ / "dense"; }
  std::filesystem::path meshDir() const { return dir_ / "mesh"; }
  std::filesystem::path textureDir() const { return dir_ / "texture"; }
  std::filesystem::path exportDir() const { return dir_ / "export"; }
  // Intrinsics given by the user (import-cameras --intrinsics-only), kept fixed by sfm.keep_intrinsics.
  std::filesystem::path knownIntrinsicsPath() const { return dir_ / "known_intrinsics.json"; }
  // A stereo-rig project (import-stereo): the rig, the right photos' folder and the frame pairs.
  std::filesystem::path stereoRigPath() const { return dir_ / "stereo_rig.json"; }
  bool isStereo() const;
  std::filesystem::path jsonPath() const { return dir_ / "project.json"; }

  std::string preset = "balanced";
  // Where stages run their tasks: the user's executor settings (executorSchema() names them; empty:
  // this computer). Never part of a fingerprint: results are the same wherever the tasks ran.
  nlohmann::json executor = nlohmann::json::object();
  std::vector<ProjectImage> images;
  std::map<std::string, StageRecord> stages;

  StageRecord& stage(const std::string& name) { return stages[name]; }
  int usableImages() const;
  void save() const;  // atomic
  nlohmann::json toJson() const;

 private:
  std::filesystem::path dir_;
  std::string image_dir_;
  nlohmann::json unknown_keys_ = nlohmann::json::object();  // kept as found, written back
};

}  // namespace parallax
