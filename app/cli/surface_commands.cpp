// CLI commands around the surface stages that are not a stage run: meshing any cloud file, and the
// manual hole repair (fill by id, undo) that the GUI's hole tool also uses.
#include <cstdio>
#include <filesystem>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "commands.h"
#include "pipeline/hole_edits.h"
#include "progress_printer.h"

namespace parallax::cli {

namespace fs = std::filesystem;

int cmdMeshCloud(const Pipeline& pipeline, const std::string& cloud, const std::string& out, const std::string& preset,
                 const nlohmann::json& overrides) {
  const nlohmann::json params = pipeline.find("mesh")->schema().resolve(presetFromName(preset.empty() ? "balanced" : preset), overrides);
  ProgressPrinter printer("mesh");
  const nlohmann::json s = meshCloudFile(cloud, params, out,
                                         Progress([&printer](double f, const std::string& m) { printer.update(f, m); }, interruptToken()));
  printer.finish();
  std::printf("Mesh: %zu vertices, %zu faces, %zu components, %zu holes (normals: %s)\nMesh file: %s\n",
              s.value("vertices", size_t(0)), s.value("faces", size_t(0)), s.value("components", size_t(0)),
              s.value("holes", size_t(0)), s.value("normals", std::string()).c_str(), out.c_str());
  return kOk;
}

int cmdFillHole(const Pipeline& pipeline, const RunRequest& req, const std::vector<int>& ids, bool undo) {
  if (!Project::exists(req.project_dir)) throw Error(req.project_dir, "no project here");
  const ProjectLock lock = lockProject(req.project_dir);
  Project project = Project::open(req.project_dir);
  std::vector<HoleEdit> edits = readHoleEdits(project);
  if (undo) {
    if (edits.empty()) throw Error(holeEditsPath(project).string(), "no manual fill to undo");
    std::printf("Undoing the fill of hole %d\n", edits.back().hole);
    edits.pop_back();
  } else {
    const fs::path listing = project.meshDir() / "holes.json";
    if (!fs::exists(listing)) throw Error(listing.string(), "no hole list yet (run holes first)");
    const auto j = nlohmann::json::parse(readTextFile(listing));
    const size_t count = j.at("holes").size();
    for (int id : ids) {
      if (id < 0 || size_t(id) >= count)
        throw Error("hole " + std::to_string(id), "does not exist: the mesh has " + std::to_string(count) + " holes (ids 0 to " +
                                                      std::to_string(count == 0 ? 0 : count - 1) + ", see " + listing.string() + ")");
      edits.push_back({id});
    }
  }
  writeHoleEdits(project, edits);
  RunRequest run = req;
  run.force = false;
  const int rc = cmdRunStages(pipeline, run, {"holes"});
  const Project after = Project::open(req.project_dir);
  const auto& s = after.stages.at("holes").summary;
  std::printf("Holes: %zu found, %zu filled, %zu refused, %zu open; watertight: %s\n", s.value("holes", size_t(0)),
              s.value("filled", size_t(0)), s.value("refused", size_t(0)), s.value("open_after", size_t(0)),
              s.value("watertight", false) ? "yes" : "no");
  return rc;
}

}  // namespace parallax::cli
