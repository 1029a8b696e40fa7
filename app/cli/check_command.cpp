// parallax-cli check: verifies a project without changing it (files present, artifacts' hashes
// against project.json, the database's integrity and stamps) and says what a rerun would redo.
#include <cstdio>
#include <filesystem>

#include "base/error.h"
#include "commands.h"
#include "io/database.h"
#include "pipeline/executor.h"
#include "project/project_lock.h"

namespace parallax::cli {

namespace fs = std::filesystem;

int cmdCheck(const Pipeline& pipeline, const std::string& dir) {
  const Project project = Project::open(dir);  // a damaged project.json throws with its reason
  int problems = 0;
  std::printf("Project %s (preset %s, %zu photos, %d usable)\n", project.dir().string().c_str(), project.preset.c_str(),
              project.images.size(), project.usableImages());
  if (const int pid = ProjectLock::holder(project.dir()))
    std::printf("  %-12s in use by process %d: a stage may be running, so what follows may change\n", "lock", pid);

  int missing = 0;
  for (const auto& im : project.images)
    if (im.usable() && !fs::exists(project.imageDir() / im.name)) {
      if (++missing <= 5) std::printf("  %-12s missing: %s\n", "photos", (project.imageDir() / im.name).string().c_str());
    }
  if (missing) {
    std::printf("  %-12s %d of %d photos missing from %s\n", "photos", missing, project.usableImages(), project.imageDir().string().c_str());
    ++problems;
  } else if (!project.images.empty()) {
    std::printf("  %-12s ok: all %d in %s\n", "photos", project.usableImages(), project.imageDir().string().c_str());
  }

  if (fs::exists(project.databasePath())) {
    const std::string why = Database::integrityProblem(project.databasePath());
    if (why.empty()) std::printf("  %-12s ok (SQLite integrity check passed)\n", "database");
    else {
      std::printf("  %-12s damaged: %s; rebuild it from the photos with: parallax-cli run --project %s --force\n", "database",
                  why.c_str(), project.dir().string().c_str());
      ++problems;
    }
  }

  const auto leftovers = recoverInterruptedWrites(project.dir(), false);
  if (leftovers.empty()) std::printf("  %-12s none from interrupted runs\n", "leftovers");
  for (const auto& l : leftovers) std::printf("  %-12s %s (the next run does this)\n", "leftovers", l.c_str());

  std::vector<std::string> redo;
  std::string first_redo;
  for (const auto& name : pipeline.stageNames()) {
    if (!pipeline.applies(project, name)) {
      std::printf("  %-12s not used by this project\n", name.c_str());
      continue;
    }
    const auto it = project.stages.find(name);
    const std::string status = it == project.stages.end() ? "never" : it->second.status;
    bool damaged = false;
    std::string why = pipeline.whyRerun(project, name, Pipeline::Verify::Full, &damaged);
    if (damaged) ++problems;
    if (why.empty() && !first_redo.empty() && status == "done") why = "after " + first_redo + " runs again";
    if (why.empty()) {
      std::printf("  %-12s up to date%s\n", name.c_str(), status == "provided" ? " (provided, not run)" : "");
      continue;
    }
    if (status == "never") std::printf("  %-12s not run yet", name.c_str());
    else std::printf("  %-12s would run again: %s", name.c_str(), why.c_str());
    // Tasks a cancelled, killed or failed run finished: the next run keeps those its plan still names.
    for (const auto& plan_name : plansOf(project, name)) {
      try {
        const TaskPlan plan = readTaskPlan(project, plan_name);
        size_t kept = 0;
        for (size_t i = 0; i < plan.count; ++i) kept += taskRecorded(project, plan, i) ? 1 : 0;
        std::printf(" (%zu of %zu tasks of an earlier run finished, in %s)", kept, plan.count, taskDir(project, plan_name).string().c_str());
      } catch (const Error&) {
      }
    }
    std::printf("\n");
    if (first_redo.empty()) first_redo = name;
    redo.push_back(name);
  }
  std::string list;
  for (const auto& r : redo) list += (list.empty() ? "" : ", ") + r;
  if (redo.empty()) std::printf("A rerun would redo nothing: every stage is up to date.\n");
  else std::printf("A rerun (parallax-cli run --project %s) would redo: %s\n", project.dir().string().c_str(), list.c_str());
  if (problems) std::printf("%d problem(s) found; a rerun repairs what it redoes.\n", problems);
  else std::printf("No damage found.\n");
  return problems ? kFailed : kOk;
}

}  // namespace parallax::cli
