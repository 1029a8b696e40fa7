#pragma once
// A pipeline stage: declares its parameters once, reads the artifacts of earlier stages from the
// project folder and writes its own. Stages never call each other; the Pipeline orders them.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "pipeline/executor.h"
#include "pipeline/param_schema.h"
#include "project/project.h"

namespace parallax {

class Stage {
 public:
  virtual ~Stage() = default;
  virtual const StageSchema& schema() const = 0;
  std::string name() const { return schema().stage; }
  // Whether this project uses the stage at all (stereo-rig projects use stereo-rig instead of dense).
  virtual bool appliesTo(const Project&) const { return true; }
  // Extra inputs that are not parameters or earlier stages (the image folder listing, for import).
  virtual std::string externalFingerprint(const Project&, const nlohmann::json& /*params*/) const { return ""; }
  // Files the stage's success leaves behind; when one has gone, the stage is not up to date.
  virtual std::vector<std::filesystem::path> outputs(const Project&) const { return {}; }
  // Folders the stage writes whole (swapped in): every file in them is recorded and verified.
  virtual std::vector<std::filesystem::path> outputFolders(const Project&) const { return {}; }
  // Stages that write database.db put project.stage(name()).stamp into it in their transaction
  // (Database::setStageStamp) and clear the stamps of stages whose rows they delete.
  virtual bool writesDatabase() const { return false; }
  // Runs the stage. Must leave the project's artifacts as they were when it throws (Cancelled or Error).
  // Returns a summary that is stored in project.json.
  virtual nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const = 0;
  // Stages that split their work into tasks (pipeline/executor.h): runs task `index` of the plan in
  // this process and writes its output file (what a cluster job does: parallax-cli task).
  virtual void runTask(const Project& project, const TaskPlan& plan, size_t index, const Progress& progress) const;
};

std::unique_ptr<Stage> makeImportStage();
std::unique_ptr<Stage> makeFeaturesStage();
std::unique_ptr<Stage> makeMatchStage();
std::unique_ptr<Stage> makeSfmStage();
std::unique_ptr<Stage> makeStereoRigStage();
std::unique_ptr<Stage> makeDenseStage();
std::unique_ptr<Stage> makeMeshStage();
std::unique_ptr<Stage> makeHolesStage();
std::unique_ptr<Stage> makeTextureStage();
std::unique_ptr<Stage> makeExportStage();

// The mesh stage's work on any cloud file, outside a project (CLI `mesh-cloud`); params resolved
// from the mesh stage's schema. Returns the stage's summary.
struct HoleEdit;
struct TriangleMesh;
// The holes stage's work on a mesh (repair, list, fill automatically + the edits), writing
// mesh_filled.ply and holes.json into dir. Returns the stage's summary. known_self_intersections:
// the count from an earlier run on this same mesh (-1: count them now). small_pieces_removed: how
// many loose pieces the mesh stage dropped, recorded with the topology before the fills (a hole is
// not a piece; the pieces are gone before holes are looked for).
nlohmann::json processHoles(TriangleMesh mesh, const std::vector<HoleEdit>& edits, const nlohmann::json& params,
                            const std::filesystem::path& dir, const Progress& progress, long long known_self_intersections = -1,
                            size_t small_pieces_removed = 0);
nlohmann::json meshCloudFile(const std::filesystem::path& cloud, const nlohmann::json& params,
                             const std::filesystem::path& out, const Progress& progress);

}  // namespace parallax
