#include "project/project.h"

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"

#include <algorithm>

namespace parallax {

namespace fs = std::filesystem;

Project Project::create(const fs::path& dir, const fs::path& image_dir) {
  ensureWritableDir(dir);
  Project p;
  p.dir_ = fs::absolute(dir).lexically_normal();
  p.setImageDir(image_dir);
  p.save();
  return p;
}

bool Project::exists(const fs::path& dir) { return fs::exists(dir / "project.json"); }

void Project::setImageDir(const fs::path& d) { image_dir_ = fs::absolute(d).lexically_normal().string(); }

fs::path Project::imageDir() const { return image_dir_; }

int Project::usableImages() const {
  int n = 0;
  for (const auto& im : images) n += im.usable() ? 1 : 0;
  return n;
}

nlohmann::json Project::toJson() const {
  nlohmann::json j;
  j["format"] = "parallax-project";
  j["format_version"] = kProjectFormatVersion;
  j["image_dir"] = image_dir_;
  j["preset"] = preset;
  if (!executor.empty()) j["executor"] = executor;
  j["images"] = nlohmann::json::array();
  for (const auto& im : images) {
    nlohmann::json ji{{"name", im.name}, {"image_id", im.image_id}, {"camera_id", im.camera_id}, {"width", im.width},
                      {"height", im.height}, {"focal_px", im.focal_px}, {"focal_source", im.focal_source},
                      {"camera", im.camera_model_name}};
    if (!im.problem.empty()) ji["problem"] = im.problem;
    if (!im.mask.empty()) ji["mask"] = im.mask;
    j["images"].push_back(ji);
  }
  j["stages"] = nlohmann::json::object();
  for (const auto& [name, s] : stages)
    j["stages"][name] = {{"status", s.status}, {"fingerprint", s.fingerprint}, {"seconds", s.seconds},
                         {"params", s.params}, {"used_params", s.used_params}, {"summary", s.summary},
                         {"outputs", s.outputs}, {"stamp", s.stamp}};
  for (auto it = unknown_keys_.begin(); it != unknown_keys_.end(); ++it) j[it.key()] = it.value();
  return j;
}

void Project::save() const { writeTextAtomic(jsonPath(), toJson().dump(2) + "\n"); }

namespace {
// A whole number from project.json: nlohmann's int conversion of 4.8e121 is undefined behaviour
// (found by fuzz_project_json), so the range is checked here.
int intField(const nlohmann::json& j, const char* key, int fallback, const fs::path& path) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  const nlohmann::json& v = j.at(key);
  if (v.is_number_integer() || v.is_number_unsigned() || v.is_number_float()) {
    const double d = v.get<double>();
    if (d >= -2147483648.0 && d <= 2147483647.0) return static_cast<int>(d);
  }
  throw Error(path.string(), std::string("damaged project file ('") + key + "' is not a whole number in range: " + v.dump() + ")");
}
}  // namespace

std::vector<std::string> Project::unknownKeys() const {
  std::vector<std::string> k;
  for (auto it = unknown_keys_.begin(); it != unknown_keys_.end(); ++it) k.push_back(it.key());
  return k;
}

Project Project::open(const fs::path& dir) {
  const fs::path path = dir / "project.json";
  if (!fs::exists(path)) throw Error(dir.string(), "not a Parallax project (no project.json)");
  const nlohmann::json j = readJsonFile(path, "damaged project file");
  Project p;
  p.dir_ = fs::absolute(dir).lexically_normal();
  try {
    if (!j.is_object() || j.value("format", "") != "parallax-project") throw Error(path.string(), "not a Parallax project file");
    const int version = intField(j, "format_version", 0, path);
    if (version > kProjectFormatVersion)
      throw Error(path.string(), "written by a newer Parallax (project format " + std::to_string(version) +
                                     "; this one reads up to " + std::to_string(kProjectFormatVersion) + "): update Parallax to open it");
    p.image_dir_ = j.at("image_dir").get<std::string>();
    p.preset = j.value("preset", "balanced");
    if (j.contains("executor") && j["executor"].is_object()) p.executor = j["executor"];
    for (const auto& ji : j.value("images", nlohmann::json::array())) {
      ProjectImage im;
      im.name = ji.at("name").get<std::string>();
      im.image_id = intField(ji, "image_id", -1, path);
      im.camera_id = intField(ji, "camera_id", -1, path);
      im.width = intField(ji, "width", 0, path);
      im.height = intField(ji, "height", 0, path);
      im.focal_px = ji.value("focal_px", 0.0);
      im.focal_source = ji.value("focal_source", "");
      im.camera_model_name = ji.value("camera", "");
      im.problem = ji.value("problem", "");
      im.mask = ji.value("mask", "");
      p.images.push_back(im);
    }
    const nlohmann::json no_stages = nlohmann::json::object();
    const nlohmann::json& stages = j.contains("stages") ? j.at("stages") : no_stages;  // const [] of a missing key is undefined
    if (!stages.is_object()) throw Error(path.string(), "damaged project file ('stages' is not an object)");
    for (auto it = stages.begin(); it != stages.end(); ++it) {
      StageRecord s;
      s.status = it.value().value("status", "never");
      s.fingerprint = it.value().value("fingerprint", "");
      s.seconds = it.value().value("seconds", 0.0);
      s.params = it.value().value("params", nlohmann::json::object());
      s.used_params = it.value().value("used_params", nlohmann::json::object());
      s.summary = it.value().value("summary", nlohmann::json::object());
      s.outputs = it.value().value("outputs", nlohmann::json::object());
      s.stamp = it.value().value("stamp", std::string());
      p.stages[it.key()] = s;
    }
    static const char* known[] = {"format", "format_version", "image_dir", "preset", "executor", "images", "stages"};
    for (auto it = j.begin(); it != j.end(); ++it)
      if (std::find(std::begin(known), std::end(known), it.key()) == std::end(known)) p.unknown_keys_[it.key()] = it.value();
    if (!p.unknown_keys_.empty()) {
      std::string names;
      for (const auto& k : p.unknownKeys()) names += (names.empty() ? "'" : ", '") + k + "'";
      logWarn(path.string(), ": unknown key(s) ", names, " (kept as they are, not used)");
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string(), std::string("damaged project file (") + e.what() + ")");
  }
  return p;
}

bool Project::isStereo() const {
  std::error_code ec;
  return std::filesystem::exists(stereoRigPath(), ec);
}

}  // namespace parallax
