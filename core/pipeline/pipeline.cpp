#include "pipeline/pipeline.h"

#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/memory_tuning.h"
#include "base/file_digest.h"
#include "base/timer.h"
#include "io/database.h"
#include "io/photo_handoff.h"
#include "pipeline/executor.h"

#include <algorithm>
#include <new>
#include <random>
#include <system_error>

#include <opencv2/core.hpp>

namespace parallax {

namespace {
std::string newStamp() {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  return hexHash(rng());
}

std::string outOfMemoryAdvice(const std::string& preset) {
  std::string s = "ran out of memory";
  if (preset != "fast")
    s += "; the " + preset + " preset needs more than this computer (or its limit) gives: try the fast preset "
         "(parallax-cli run --preset fast, or Preset: Fast in the GUI), or close other programs";
  else s += " even with the fast preset: use fewer or smaller photos, or close other programs";
  return s + ". The project is as it was before this stage";
}
}  // namespace

Pipeline::Pipeline() {
  stages_.push_back(makeImportStage());
  stages_.push_back(makeFeaturesStage());
  stages_.push_back(makeMatchStage());
  stages_.push_back(makeSfmStage());
  stages_.push_back(makeStereoRigStage());
  stages_.push_back(makeDenseStage());
  stages_.push_back(makeMeshStage());
  stages_.push_back(makeHolesStage());
  stages_.push_back(makeTextureStage());
  stages_.push_back(makeExportStage());
}

const Stage* Pipeline::find(const std::string& name) const {
  for (const auto& s : stages_)
    if (s->name() == name) return s.get();
  return nullptr;
}

std::vector<std::string> Pipeline::stageNames() const {
  std::vector<std::string> n;
  for (const auto& s : stages_) n.push_back(s->name());
  return n;
}

bool Pipeline::applies(const Project& project, const std::string& stage) const {
  const Stage* s = find(stage);
  if (!s) throw Error("stage '" + stage + "'", "unknown");
  return s->appliesTo(project);
}

nlohmann::json Pipeline::resolveParams(const Project& project, const std::string& stage, const nlohmann::json& overrides) const {
  const Stage* s = find(stage);
  if (!s) throw Error("stage '" + stage + "'", "unknown");
  nlohmann::json merged = nlohmann::json::object();
  auto it = project.stages.find(stage);
  if (it != project.stages.end() && it->second.params.is_object()) merged = it->second.params;
  if (overrides.is_object())
    for (auto o = overrides.begin(); o != overrides.end(); ++o) merged[o.key()] = o.value();
  return s->schema().resolve(presetFromName(project.preset), merged);
}

std::string Pipeline::fingerprint(const Project& project, const std::string& stage, const nlohmann::json& params) const {
  // Chains through the earlier stages, so a change upstream makes everything below it stale.
  uint64_t h = fnv1a(stage);
  for (const auto& s : stages_) {
    if (s->name() == stage) break;
    auto it = project.stages.find(s->name());
    h = fnv1a(it == project.stages.end() ? std::string("none") : it->second.fingerprint, h);
  }
  nlohmann::json hashed = params;
  for (const auto& spec : find(stage)->schema().params)
    if (spec.added_later && hashed.is_object() && hashed.contains(spec.name) && hashed[spec.name] == spec.def) hashed.erase(spec.name);
  h = fnv1a(hashed.dump(), h);
  h = fnv1a(find(stage)->externalFingerprint(project, params), h);
  return hexHash(h);
}

bool Pipeline::outputsPresent(const Project& project, const std::string& stage) const {
  for (const auto& f : find(stage)->outputs(project))
    if (!std::filesystem::exists(f)) return false;
  return true;
}

std::vector<std::filesystem::path> Pipeline::recordedFiles(const Project& project, const std::string& stage) const {
  const Stage* s = find(stage);
  std::vector<std::filesystem::path> files = s->outputs(project);
  for (const auto& dir : s->outputFolders(project)) {
    std::error_code ec;
    for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != std::filesystem::recursive_directory_iterator();
         it.increment(ec))
      if (it->is_regular_file(ec)) files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}

namespace {
std::string relativeKey(const Project& project, const std::filesystem::path& f) {
  return f.lexically_relative(project.dir()).generic_string();
}
}  // namespace

std::string Pipeline::whyRerun(const Project& project, const std::string& stage, Verify verify, bool* damaged) const {
  if (damaged) *damaged = false;
  auto damage = [&](std::string why) {
    if (damaged) *damaged = true;
    return why;
  };
  const Stage* s = find(stage);
  if (!s) throw Error("stage '" + stage + "'", "unknown");
  if (!s->appliesTo(project)) return "";
  auto it = project.stages.find(stage);
  if (it == project.stages.end() || it->second.status == "never") return "never run";
  const StageRecord& rec = it->second;
  if (rec.status == "provided") return "";
  if (rec.status == "stale") return "an earlier stage ran again since";
  if (rec.status != "done") return "its last run did not finish (status '" + rec.status + "')";
  for (const auto& f : s->outputs(project))
    if (!std::filesystem::exists(f)) return damage(f.string() + " has gone");
  for (auto o = rec.outputs.begin(); o != rec.outputs.end(); ++o) {
    const std::string why = fileChangedReason(project.dir() / o.key(), FileDigest::fromJson(o.value()), verify == Verify::Full);
    if (!why.empty()) return damage(why);
  }
  if (s->writesDatabase() && !rec.stamp.empty() && Database::readStageStamp(project.databasePath(), stage) != rec.stamp)
    return damage(project.databasePath().string() + " was rewritten after this stage finished (an interrupted run?)");
  nlohmann::json params;
  try {
    params = resolveParams(project, stage);
  } catch (const Error& e) {
    return std::string("its parameters are invalid (") + e.what() + ")";
  }
  if (rec.fingerprint != fingerprint(project, stage, params)) return "its parameters or inputs changed";
  return "";
}

bool Pipeline::upToDate(const Project& project, const std::string& stage) const { return whyRerun(project, stage).empty(); }

Pipeline::RunResult Pipeline::runStage(Project& project, const std::string& stage, const nlohmann::json& overrides,
                                       const Progress& progress, bool force) const {
  const Stage* s = find(stage);
  if (!s) throw Error("stage '" + stage + "'", "unknown");
  if (!s->appliesTo(project)) {
    RunResult unused;
    unused.skipped = unused.not_used = true;
    logInfo(stage, ": not used by this project", project.isStereo() ? " (a stereo-rig project: stereo-rig makes the dense cloud)" : "");
    return unused;
  }
  // The earlier stages must be done and current.
  for (const auto& prev : stages_) {
    if (prev->name() == stage) break;
    if (!prev->appliesTo(project)) continue;
    auto it = project.stages.find(prev->name());
    if (it == project.stages.end() || (it->second.status != "done" && it->second.status != "provided"))
      throw Error("stage '" + stage + "'", "needs '" + prev->name() + "' to run first");
  }
  if (auto it = project.stages.find(stage); it != project.stages.end() && it->second.status == "provided") {
    RunResult provided;
    provided.skipped = true;
    provided.summary = it->second.summary;
    logInfo(stage, ": provided (", it->second.summary.value("provided", std::string("given")), "), not run");
    return provided;
  }
  Project next = project;  // edits land in the project only when the stage succeeds
  StageRecord& rec = next.stage(stage);
  if (overrides.is_object())
    for (auto o = overrides.begin(); o != overrides.end(); ++o) rec.params[o.key()] = o.value();
  const nlohmann::json params = resolveParams(next, stage);
  RunResult result;
  const std::string why = whyRerun(next, stage);
  if (!force && why.empty()) {
    result.skipped = true;
    result.summary = rec.summary;
    logInfo(stage, ": up to date, skipped");
    return result;
  }
  if (rec.status == "done" && !force) logInfo(stage, ": running again: ", why);
  next.stage(stage).stamp = newStamp();
  // What the stage freed goes back to the system when it ends (the GUI lives on after it).
  struct ReleaseFreeMemoryAtEnd {
    bool keep_photos;
    ~ReleaseFreeMemoryAtEnd() {
      // The photos import decoded live until the next stage (features) has ended, whatever its end.
      if (!keep_photos) photo_handoff::clear();
      releaseFreeMemory();
    }
  } release_at_end{stage == "import"};
  Timer timer;
  try {
    result.summary = s->run(next, params, progress);
  } catch (const std::bad_alloc&) {
    throw Error("stage '" + stage + "'", outOfMemoryAdvice(project.preset));
  } catch (const cv::Exception& e) {
    if (e.code == cv::Error::StsNoMem || std::string(e.what()).find("Failed to allocate") != std::string::npos)
      throw Error("stage '" + stage + "'", outOfMemoryAdvice(project.preset));
    throw Error("stage '" + stage + "'", std::string("failed inside OpenCV (") + e.err + ")");
  } catch (const std::system_error& e) {
    if (e.code() == std::errc::resource_unavailable_try_again || e.code() == std::errc::not_enough_memory)
      throw Error("stage '" + stage + "'", outOfMemoryAdvice(project.preset));
    throw;
  } catch (const DiskFull&) {
    // A full disk: the finished tasks kept for a resume (tasks/STAGE/) go too, so the space comes
    // back and the project is exactly as before the stage. Other failures keep them.
    clearTasks(next, stage);
    throw;
  }
  result.seconds = timer.seconds();
  StageRecord& done = next.stage(stage);
  done.status = "done";
  done.fingerprint = fingerprint(next, stage, params);  // import may change its external inputs
  done.seconds = result.seconds;
  done.used_params = params;
  done.summary = result.summary;
  done.outputs = nlohmann::json::object();
  for (const auto& f : recordedFiles(next, stage)) done.outputs[relativeKey(next, f)] = digestFile(f).toJson();
  // Stages below this one read what this one rewrote: they must run again.
  bool below = false;
  for (const auto& other : stages_) {
    if (below) {
      auto it = next.stages.find(other->name());
      if (it != next.stages.end() && it->second.status == "done") it->second.status = "stale";
    }
    below = below || other->name() == stage;
  }
  next.save();
  project = std::move(next);
  return result;
}

}  // namespace parallax
