#pragma once
// Orders the stages, resolves their parameters (preset + project overrides + command-line
// overrides), skips stages whose inputs and parameters are unchanged (fingerprints), and saves
// the project after each stage. Cancelling or failing leaves project.json as it was.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/stage.h"

namespace parallax {

class Pipeline {
 public:
  Pipeline();
  const std::vector<std::unique_ptr<Stage>>& stages() const { return stages_; }
  const Stage* find(const std::string& name) const;  // nullptr when unknown
  std::vector<std::string> stageNames() const;
  // False for a stage this project does not use (dense in a stereo-rig project, stereo-rig elsewhere).
  bool applies(const Project& project, const std::string& stage) const;

  // Effective parameters of a stage for this project (throws Error on an invalid override).
  nlohmann::json resolveParams(const Project& project, const std::string& stage, const nlohmann::json& overrides = {}) const;
  std::string fingerprint(const Project& project, const std::string& stage, const nlohmann::json& params) const;
  bool upToDate(const Project& project, const std::string& stage) const;
  // False when a file the stage's last success left behind has gone.
  bool outputsPresent(const Project& project, const std::string& stage) const;

  // Why the stage would run again (in words), empty when it is up to date. Verify::Full reads every
  // recorded output's content (parallax-cli check); Quick only when its size or time changed.
  enum class Verify { Quick, Full };
  // *damaged (when given): the stage's finished results are no longer what it recorded (a file
  // gone or changed, the database rewritten), as opposed to a stage not run or out of date.
  std::string whyRerun(const Project& project, const std::string& stage, Verify verify = Verify::Quick,
                       bool* damaged = nullptr) const;
  // The files a stage's success is recorded by (outputs and every file in its output folders).
  std::vector<std::filesystem::path> recordedFiles(const Project& project, const std::string& stage) const;

  struct RunResult {
    bool skipped = false;
    bool not_used = false;  // the project does not use this stage (skipped too)
    double seconds = 0;
    nlohmann::json summary;
  };
  // overrides are saved into the project as the stage's params (so the next run sees them).
  RunResult runStage(Project& project, const std::string& stage, const nlohmann::json& overrides,
                     const Progress& progress, bool force = false) const;

 private:
  std::vector<std::unique_ptr<Stage>> stages_;
};

}  // namespace parallax
