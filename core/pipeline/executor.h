#pragma once
// Where a stage's tasks run (docs/ARCHITECTURE.md: tasks). A stage that does the same work many
// times splits it into tasks that read only project files and the task plan, and write only their
// own output file under tasks/STAGE/ (atomically, then a done record). The local executor runs them
// on the thread pool; the Slurm executor submits them as one job array whose array tasks run
// `parallax-cli task PROJECT --stage STAGE --index I` on the cluster's nodes. Finished tasks are
// kept: a killed or cancelled run resumes at the unfinished ones. The stage then merges the
// outputs (and removes tasks/STAGE/).
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "pipeline/param_schema.h"
#include "project/project.h"

namespace parallax {

// The executor's settings, in the same schema as a stage's parameters ("executor.type",
// "executor.slurm_partition", ...). Kept in project.json; they never change a result, so they are
// not part of any stage's fingerprint.
const StageSchema& executorSchema();

struct TaskPlan {
  std::string stage;
  size_t count = 0;
  // What every task needs besides project files (the stage's parameters, the items of each task);
  // written to tasks/STAGE/plan.json, where `parallax-cli task` reads it.
  nlohmann::json data;
  // The local executor runs the tasks in turn, each using every core itself (dense depth maps:
  // two at once would need twice the memory for no gain). Not part of the plan's content.
  bool one_at_a_time = false;
  // A stage's single-machine step as one task (the mapper): a cluster gives it every core of a
  // node (sbatch --exclusive) instead of the cores per task. Not part of the plan's content.
  bool whole_node = false;
};

std::filesystem::path taskDir(const Project& project, const std::string& stage);
std::filesystem::path taskOutput(const Project& project, const std::string& stage, size_t index, const std::string& ext);
// The fingerprint a finished task records: the plan's content and the task's index.
std::string taskFingerprint(const TaskPlan& plan, size_t index);
bool taskFinished(const Project& project, const TaskPlan& plan, size_t index, const std::filesystem::path& output);
// Task `index` left its record (written after its output; what `check` counts).
bool taskRecorded(const Project& project, const TaskPlan& plan, size_t index);
void markTaskFinished(const Project& project, const TaskPlan& plan, size_t index);
// Removes task `index`'s record: its outputs are no longer all there (a stage that checks its own
// files finds one gone), so the task must run again.
void forgetTaskFinished(const Project& project, const TaskPlan& plan, size_t index);
TaskPlan readTaskPlan(const Project& project, const std::string& stage);  // throws Error naming the file

// Runs one task in this process (what the local executor does per task, and a cluster job once).
using TaskFunction = std::function<void(size_t index, const Progress&)>;

// One plan of a chain handed to an executor: its tasks may start only when every task of the plans
// before it has finished (dense: the geometric maps read the photometric maps of other views).
struct ChainLink {
  const TaskPlan* plan = nullptr;
  TaskFunction local;                   // runs task i here (and records it)
  std::function<bool(size_t)> finished; // task i's output and record are there
  double weight = 1.0;                  // its share of the chain's progress, relative to the others
  std::function<void()> on_finished;    // optional: called once every task of the plan is finished
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::string name() const = 0;
  // How many work items of a kind ("images", "pairs") each task should get, for n items in all.
  virtual size_t itemsPerTask(size_t items, const std::string& kind) const = 0;
  // Runs every unfinished task of the chain's plans, plan by plan in order; returns when all are
  // finished. Throws Cancelled (after stopping what runs elsewhere) or Error naming the failed task.
  virtual void runChain(const Project& project, const std::vector<ChainLink>& chain, const Progress& progress) const = 0;
  // A chain of one plan.
  void run(const Project& project, const TaskPlan& plan, const TaskFunction& local, const std::function<bool(size_t)>& finished,
           const Progress& progress) const {
    ChainLink link;
    link.plan = &plan;
    link.local = local;
    link.finished = finished;
    runChain(project, {link}, progress);
  }
};

// The part [from, to) of a chain's progress that its plan k covers (by the links' weights).
std::pair<double, double> chainRange(const std::vector<ChainLink>& chain, size_t k);

// The executor the project's settings name (project.executor, resolved against executorSchema()).
std::unique_ptr<Executor> makeExecutor(const Project& project);
std::unique_ptr<Executor> makeLocalExecutor();
std::unique_ptr<Executor> makeSlurmExecutor(const nlohmann::json& settings);

// The items [first, last) of task `index` when each task gets `per` of `items` (the last fewer).
std::pair<size_t, size_t> taskItems(size_t per, size_t items, size_t index);

// Writes the plan, runs its unfinished tasks on the project's executor. `local` runs task i here.
// output(i) is the file task i writes; a task counts as finished when it and its record are there.
void runTasks(const Project& project, const TaskPlan& plan, const TaskFunction& local,
              const std::function<std::filesystem::path(size_t)>& output, const Progress& progress);
// Plans that follow one another (each waits for every task of the one before), as runTasks does
// for one. A cluster gets them all at once, each array depending on the one before (afterok), so
// the next plan's tasks start the moment the last of the previous finishes.
struct ChainedPlan {
  TaskPlan plan;
  TaskFunction local;
  std::function<std::filesystem::path(size_t)> output;
  double weight = 1.0;                 // share of the progress, relative to the other plans
  std::function<void()> on_finished;   // optional: called once every task of the plan is finished
};
void runTaskChain(const Project& project, const std::vector<ChainedPlan>& chain, const Progress& progress);
// A stage's single-machine step as one task (the mapper, the Poisson solver): the task fills the
// folder tasks/STAGE/task_0.out/ (under a temporary name, renamed when whole). On this computer it
// runs in this thread; on a cluster it is a job of its own on a whole node (TaskPlan::whole_node).
// `data` names the step's inputs (its parameters, the stamps of the stages it reads), so a folder
// kept from an interrupted run is reused only when they are the same. Returns the finished folder:
// the stage moves it, or `first_moved` (a file in it) and then what else it needs, into place, then
// calls clearTasks. Once that is gone from the folder the task counts as not done (a kill after
// the move: the rerun computes it again rather than trust a folder that lacks it).
using WholeNodeWork = std::function<void(const std::filesystem::path& dir, const Progress& progress)>;
std::filesystem::path runWholeNodeTask(const Project& project, const std::string& stage, const nlohmann::json& data,
                                       const WholeNodeWork& work, const Progress& progress, const std::string& first_moved = "");
// The same task as a plan of a chain (queued behind the plans before it): texture's layout.
ChainedPlan wholeNodePlan(const Project& project, const std::string& stage, const nlohmann::json& data, const WholeNodeWork& work,
                          const std::string& first_moved = "");
// What the task does wherever it runs (a stage's runTask calls it with the same work).
void runWholeNodeTaskHere(const Project& project, const std::string& stage, const WholeNodeWork& work, const Progress& progress);
// The stamp a stage recorded in project.json ("" when it has not run): an input's fingerprint.
std::string stageStamp(const Project& project, const std::string& stage);

// The stage a plan belongs to: a stage's plans are named STAGE or STAGE.PHASE (dense.photometric).
std::string planStage(const std::string& plan_name);
// The plans under tasks/ that belong to `stage`.
std::vector<std::string> plansOf(const Project& project, const std::string& stage);
// Cluster jobs an earlier run submitted and did not see finish (the program was closed or killed):
// (plan name, Slurm job id) from tasks/*/slurm_job. Running the stage again follows them when they
// are still queued.
std::vector<std::pair<std::string, std::string>> recordedClusterJobs(const Project& project);
// Removes tasks/STAGE/ after the stage merged its outputs.
void clearTasks(const Project& project, const std::string& stage);

}  // namespace parallax
