#include "pipeline/executor.h"

#include <algorithm>
#include <mutex>
#include <sstream>

#include <opencv2/core.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/thread_pool.h"
#include "pipeline/stage.h"
#include "tasks/task_record.h"

namespace parallax {

namespace fs = std::filesystem;

const StageSchema& executorSchema() {
  static const StageSchema s{
      "slurm",
      "Where the work runs",
      {
          {"partition", "Cluster partition", ParamLevel::Basic, ParamType::Text, "", 0, 0, "",
           "the Slurm partition the jobs go to (empty: the cluster's default partition)"},
          {"cpus", "Cores per job", ParamLevel::Basic, ParamType::Int, 2, 1, 256, "cores", "cores each array task asks for (sbatch --cpus-per-task)"},
          {"mem", "Memory per job", ParamLevel::Basic, ParamType::Int, 4000, 100, 4000000, "MB", "memory each array task asks for (sbatch --mem)"},
          {"time", "Time limit per job", ParamLevel::Basic, ParamType::Int, 60, 1, 100000, "minutes",
           "wall-clock limit of each array task (sbatch --time); a task that runs out of it is submitted again"},
          {"max_running", "Most jobs at once", ParamLevel::More, ParamType::Int, 0, 0, 100000, "jobs",
           "at most this many array tasks run at the same time (sbatch --array=...%N; 0: as many as the cluster gives)"},
          {"retries", "Tries again after a failure", ParamLevel::More, ParamType::Int, 2, 0, 20, "times",
           "a task that fails (killed, out of time, a node lost) is submitted again up to this many times"},
          {"images_per_task", "Photos per job (features)", ParamLevel::More, ParamType::Int, 0, 0, 100000, "photos",
           "features: photos handled by one array task (0: automatic, about 4 tasks per slot: the partition's cores / cores per job; "
           "Slurm starts array tasks about once a second per free slot, so a task should run for at least several seconds)"},
          {"pairs_per_task", "Photo pairs per job", ParamLevel::More, ParamType::Int, 0, 0, 10000000, "pairs",
           "match: photo pairs handled by one array task (0: automatic, as for photos)"},
          {"views_per_task", "Photos per job (dense, texture)", ParamLevel::More, ParamType::Int, 0, 0, 100000, "views",
           "dense: depth maps computed by one array task, in each of its two phases (PMVS: always one view cluster per task); texture: photos whose visible faces one array task finds (0: automatic, as for photos)"},
          {"poll_seconds", "Look at the queue every", ParamLevel::More, ParamType::Float, 2.0, 0.2, 600, "s",
           "how often the job states are read from squeue"},
      }};
  return s;
}

fs::path taskDir(const Project& project, const std::string& stage) { return project.dir() / "tasks" / stage; }

fs::path taskOutput(const Project& project, const std::string& stage, size_t index, const std::string& ext) {
  return taskDir(project, stage) / ("task_" + std::to_string(index) + ext);
}

namespace {
fs::path planPath(const Project& project, const std::string& stage) { return taskDir(project, stage) / "plan.json"; }
fs::path recordPath(const Project& project, const std::string& stage, size_t index) {
  return taskDir(project, stage) / ("task_" + std::to_string(index) + ".done");
}
}  // namespace

std::string taskFingerprint(const TaskPlan& plan, size_t index) {
  return hexHash(fnv1a(std::to_string(index), fnv1a(plan.data.dump(), fnv1a(plan.stage))));
}

bool taskFinished(const Project& project, const TaskPlan& plan, size_t index, const fs::path& output) {
  return fs::exists(output) && taskDone(recordPath(project, plan.stage, index), taskFingerprint(plan, index));
}

bool taskRecorded(const Project& project, const TaskPlan& plan, size_t index) {
  return taskDone(recordPath(project, plan.stage, index), taskFingerprint(plan, index));
}

void markTaskFinished(const Project& project, const TaskPlan& plan, size_t index) {
  markTaskDone(recordPath(project, plan.stage, index), taskFingerprint(plan, index));
}

void forgetTaskFinished(const Project& project, const TaskPlan& plan, size_t index) {
  std::error_code ec;
  fs::remove(recordPath(project, plan.stage, index), ec);
}

TaskPlan readTaskPlan(const Project& project, const std::string& stage) {
  const fs::path path = planPath(project, stage);
  if (!fs::exists(path)) throw Error(path.string(), "no task plan here (the stage is not running its tasks)");
  const nlohmann::json j = readJsonFile(path, "not a task plan");
  TaskPlan plan;
  plan.stage = j.value("stage", "");
  plan.count = j.value("count", size_t(0));
  plan.data = j.value("data", nlohmann::json::object());
  if (plan.stage != stage) throw Error(path.string(), "is the plan of stage '" + plan.stage + "', not '" + stage + "'");
  return plan;
}

namespace {

// OpenCV's threads off while it lives (restored to what they were).
class OpenCvThreadsOff {
 public:
  OpenCvThreadsOff() : before_(cv::getNumThreads()) { cv::setNumThreads(1); }
  ~OpenCvThreadsOff() { cv::setNumThreads(before_); }
  OpenCvThreadsOff(const OpenCvThreadsOff&) = delete;
  OpenCvThreadsOff& operator=(const OpenCvThreadsOff&) = delete;

 private:
  int before_;
};

class LocalExecutor : public Executor {
 public:
  std::string name() const override { return "local"; }
  size_t itemsPerTask(size_t items, const std::string&) const override {
    // Enough tasks to keep every core busy to the end, few enough that each file is worth it.
    const size_t tasks = 8 * static_cast<size_t>(std::max(1, ThreadPool::global().size()));
    return std::max<size_t>(1, (items + tasks - 1) / tasks);
  }
  void runChain(const Project&, const std::vector<ChainLink>& chain, const Progress& progress) const override {
    for (size_t k = 0; k < chain.size(); ++k) {
      const auto [from, to] = chainRange(chain, k);
      runPlan(*chain[k].plan, chain[k].local, chain[k].finished, progress.sub(from, to));
      if (chain[k].on_finished) chain[k].on_finished();
    }
  }

 private:
  static void runPlan(const TaskPlan& plan, const TaskFunction& local, const std::function<bool(size_t)>& finished,
                      const Progress& progress) {
    std::vector<size_t> todo;
    for (size_t i = 0; i < plan.count; ++i)
      if (!finished(i)) todo.push_back(i);
    if (plan.one_at_a_time) {
      for (size_t k = 0; k < todo.size(); ++k) {
        progress.check();
        local(todo[k], progress.sub(static_cast<double>(k) / todo.size(), static_cast<double>(k + 1) / todo.size()));
      }
      return;
    }
    std::mutex m;
    size_t done = plan.count - todo.size();
    // The tasks fill every core between them, so OpenCV's own parallel loops inside a task (SIFT's
    // pyramid, its extrema, descriptors) would only add threads that compete for the same cores.
    const OpenCvThreadsOff opencv_off;
    ThreadPool::global().parallelFor(todo.size(), [&](size_t k) {
      progress.check();
      local(todo[k], Progress(nullptr, progress.token()));  // cancellable inside a task, reporting here
      std::lock_guard<std::mutex> lock(m);
      ++done;
      progress.report(static_cast<double>(done) / plan.count, std::to_string(done) + " of " + std::to_string(plan.count) + " tasks done");
    });
  }
};

}  // namespace

std::unique_ptr<Executor> makeLocalExecutor() { return std::make_unique<LocalExecutor>(); }

std::unique_ptr<Executor> makeExecutor(const Project& project) {
  const std::string type = project.executor.value("type", "local");
  if (type == "local") return makeLocalExecutor();
  if (type == "slurm") {
    const nlohmann::json overrides = project.executor.value("slurm", nlohmann::json::object());
    return makeSlurmExecutor(executorSchema().resolve(Preset::Balanced, overrides));
  }
  throw Error(project.jsonPath().string(), "executor '" + type + "' is unknown (local or slurm)");
}

std::pair<double, double> chainRange(const std::vector<ChainLink>& chain, size_t k) {
  double total = 0, before = 0;
  for (size_t i = 0; i < chain.size(); ++i) {
    total += chain[i].weight;
    if (i < k) before += chain[i].weight;
  }
  if (total <= 0) return {0.0, 1.0};
  return {before / total, (before + chain[k].weight) / total};
}

void runTasks(const Project& project, const TaskPlan& plan, const TaskFunction& local,
              const std::function<fs::path(size_t)>& output, const Progress& progress) {
  ChainedPlan c;
  c.plan = plan;
  c.local = local;
  c.output = output;
  runTaskChain(project, {c}, progress);
}

void runTaskChain(const Project& project, const std::vector<ChainedPlan>& chain, const Progress& progress) {
  const auto executor = makeExecutor(project);
  // Every plan is on disk before any task runs: a cluster holds the later plans' tasks in its
  // queue until the earlier ones finish, then they read their plan.
  std::vector<ChainLink> links;
  for (const ChainedPlan& c : chain) {
    const TaskPlan& plan = c.plan;
    fs::create_directories(taskDir(project, plan.stage));
    const fs::path plan_file = planPath(project, plan.stage);
    const std::string text = nlohmann::json{{"stage", plan.stage}, {"count", plan.count}, {"data", plan.data}}.dump() + "\n";
    // Rewritten only when it changed, so a run that follows jobs still in the queue sees the same plan.
    if (!fs::exists(plan_file) || readTextFile(plan_file) != text) writeTextAtomic(plan_file, text);
    const auto finished = [&project, &c](size_t i) { return taskFinished(project, c.plan, i, c.output(i)); };
    size_t kept = 0;
    for (size_t i = 0; i < plan.count; ++i) kept += finished(i) ? 1 : 0;
    if (kept > 0) logInfo(plan.stage, ": ", kept, " of ", plan.count, " tasks already done, kept");
    const TaskFunction run_and_record = [&project, &c](size_t i, const Progress& p) {
      c.local(i, p);
      markTaskFinished(project, c.plan, i);
    };
    // The executor calls on_finished when the plan's tasks are done; that they all left their
    // output is checked first, whichever executor ran them.
    const auto on_finished = [&c, finished] {
      for (size_t i = 0; i < c.plan.count; ++i)
        if (!finished(i)) throw Error(c.plan.stage, "task " + std::to_string(i) + " did not leave its output " + c.output(i).string());
      if (c.on_finished) c.on_finished();
    };
    links.push_back(ChainLink{&c.plan, run_and_record, finished, c.weight, on_finished});
  }
  executor->runChain(project, links, progress);
}

ChainedPlan wholeNodePlan(const Project& project, const std::string& stage, const nlohmann::json& data, const WholeNodeWork& work,
                          const std::string& first_moved) {
  ChainedPlan c;
  c.plan.stage = stage;
  c.plan.count = 1;
  c.plan.one_at_a_time = true;  // here: in this thread, its progress reported as it goes
  c.plan.whole_node = true;     // on a cluster: every core of a node
  c.plan.data = data;
  const fs::path out = taskOutput(project, stage, 0, ".out");
  c.local = [&project, stage, work](size_t, const Progress& p) { runWholeNodeTaskHere(project, stage, work, p); };
  c.output = [out, first_moved](size_t) { return first_moved.empty() ? out : out / first_moved; };
  return c;
}

fs::path runWholeNodeTask(const Project& project, const std::string& stage, const nlohmann::json& data, const WholeNodeWork& work,
                          const Progress& progress, const std::string& first_moved) {
  runTaskChain(project, {wholeNodePlan(project, stage, data, work, first_moved)}, progress);
  return taskOutput(project, stage, 0, ".out");
}

void runWholeNodeTaskHere(const Project& project, const std::string& stage, const WholeNodeWork& work, const Progress& progress) {
  const fs::path out = taskOutput(project, stage, 0, ".out");
  const fs::path tmp = tempPathFor(out);
  try {
    ensureWritableDir(tmp);
    work(tmp, progress);
    swapInDirectory(tmp, out);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
}

std::string stageStamp(const Project& project, const std::string& stage) {
  const auto it = project.stages.find(stage);
  return it == project.stages.end() ? std::string() : it->second.stamp;
}

void Stage::runTask(const Project&, const TaskPlan& plan, size_t, const Progress&) const {
  throw Error("stage '" + name() + "'", "has no tasks to run (plan of '" + plan.stage + "')");
}

std::pair<size_t, size_t> taskItems(size_t per, size_t items, size_t index) {
  return {std::min(items, index * per), std::min(items, (index + 1) * per)};
}

std::string planStage(const std::string& plan_name) { return plan_name.substr(0, plan_name.find('.')); }

std::vector<std::string> plansOf(const Project& project, const std::string& stage) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(project.dir() / "tasks", ec)) {
    const std::string name = e.path().filename().string();
    if (planStage(name) == stage && fs::exists(e.path() / "plan.json")) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::pair<std::string, std::string>> recordedClusterJobs(const Project& project) {
  std::vector<std::pair<std::string, std::string>> jobs;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(project.dir() / "tasks", ec)) {
    const fs::path file = e.path() / "slurm_job";
    if (!fs::is_regular_file(file, ec)) continue;
    std::istringstream in(readTextFile(file));
    std::string id;
    if (in >> id) jobs.push_back({e.path().filename().string(), id});
  }
  std::sort(jobs.begin(), jobs.end());
  return jobs;
}

void clearTasks(const Project& project, const std::string& stage) {
  std::error_code ec;
  // The stage's plans, every phase's (tasks/dense.photometric/ goes with dense), or that one phase's.
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(project.dir() / "tasks", ec)) {
    const std::string name = e.path().filename().string();
    if (name == stage || name.rfind(stage + ".", 0) == 0) dirs.push_back(e.path());
  }
  for (const auto& d : dirs) fs::remove_all(d, ec);
  fs::remove(project.dir() / "tasks", ec);  // only when empty
}

}  // namespace parallax
