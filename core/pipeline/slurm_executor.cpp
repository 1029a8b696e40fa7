// The Slurm executor: one batch script per stage, the unfinished tasks submitted as one job array
// (sbatch --array, throttled with %N; a plan that must wait for another with --dependency=afterok),
// followed with squeue, failed tasks submitted again up to a limit, everything cancelled with
// scancel when the user cancels. The project folder must be on a file system every node shares:
// each array task first checks it can read project.json.
#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "base/subprocess.h"
#include "pipeline/executor.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The parallax-cli the jobs run: $PARALLAX_CLI, else the one beside this program (installed, or
// the build tree's app/ folder for the GUI and the tests).
std::string cliForJobs() {
  if (const char* env = std::getenv("PARALLAX_CLI"); env && *env) return fs::absolute(env).string();
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& c : {exe.parent_path() / "parallax-cli", exe.parent_path().parent_path() / "app" / "parallax-cli"})
      if (fs::exists(c)) return c.string();
  }
  throw Error("executor slurm", "cannot find parallax-cli for the cluster jobs (set PARALLAX_CLI to its path)");
}

// "0-3,7,9-10" for the array's indices.
std::string arrayRanges(const std::vector<size_t>& idx) {
  std::string s;
  for (size_t a = 0; a < idx.size();) {
    size_t b = a;
    while (b + 1 < idx.size() && idx[b + 1] == idx[b] + 1) ++b;
    if (!s.empty()) s += ",";
    s += std::to_string(idx[a]);
    if (b > a) s += "-" + std::to_string(idx[b]);
    a = b + 1;
  }
  return s;
}

std::string lastLine(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

std::string firstLine(const std::string& text) {
  std::string s = text.substr(0, text.find('\n'));
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

class SlurmExecutor : public Executor {
 public:
  explicit SlurmExecutor(nlohmann::json settings) : s_(std::move(settings)) {}
  std::string name() const override { return "slurm"; }

  size_t itemsPerTask(size_t items, const std::string& kind) const override {
    size_t per = static_cast<size_t>(s_.at(kind + "_per_task").get<int>());
    if (per == 0) {
      // Automatic: about 4 tasks per slot of the partition (its cores / cores per task), so that
      // every slot stays busy to the end while Slurm's start-up cost (about a second per task
      // and slot, measured on the one-node bed) stays small beside the work.
      const size_t slots = std::max<size_t>(1, partitionCpus() / static_cast<size_t>(s_.at("cpus").get<int>()));
      per = std::max<size_t>(1, (items + 4 * slots - 1) / (4 * slots));
    }
    // Slurm's default MaxArraySize is 1001: keep every plan within 1000 array tasks.
    return std::max<size_t>(per, (items + 999) / 1000);
  }

  void runChain(const Project& project, const std::vector<ChainLink>& chain, const Progress& progress) const override {
    for (const char* tool : {"sbatch", "squeue", "scancel"})
      if (findOnPath(tool).empty())
        throw Error("executor slurm", std::string(tool) + " not found on PATH: install Slurm's client tools (Debian: slurm-client), "
                                      "or run on this computer with --executor local");
    // Every plan's array goes into the queue now, each after the one before (afterok), so the
    // next plan's tasks start the moment the last of the previous finishes, not when this process
    // next looks at the queue. A plan whose tasks were all finished before is not submitted.
    std::vector<std::string> jobs(chain.size());
    std::string previous;
    bool queue_ahead = true;
    for (size_t k = 0; k < chain.size(); ++k) {
      const TaskPlan& plan = *chain[k].plan;
      const fs::path script = writeScript(project, plan);
      jobs[k] = followable(project, plan);
      std::vector<size_t> todo;
      for (size_t i = 0; i < plan.count; ++i)
        if (!chain[k].finished(i)) todo.push_back(i);
      if (jobs[k].empty() && !todo.empty() && queue_ahead) {
        try {
          jobs[k] = submit(plan, script, todo, previous);
        } catch (const Error& e) {
          // The dependency may name a job the controller no longer knows: this plan and the
          // ones after it are then submitted on their own once the plans before are finished.
          if (previous.empty()) throw;
          logInfo(plan.stage, ": not queued after job ", previous, " (", e.what(), "); it is submitted when that job is done");
          queue_ahead = false;
          continue;
        }
        recordJob(project, plan, jobs[k]);
        logInfo(plan.stage, ": submitted ", todo.size(), " task(s) as Slurm job array ", jobs[k],
                previous.empty() ? std::string() : " (to start when job " + previous + " is done)");
      }
      if (!jobs[k].empty()) previous = jobs[k];
    }
    for (size_t k = 0; k < chain.size(); ++k) {
      const auto [from, to] = chainRange(chain, k);
      try {
        follow(project, *chain[k].plan, chain[k].finished, jobs[k], progress.sub(from, to), [&] {
          // A task of this plan failed and goes again: the later arrays wait on a job that can no
          // longer succeed; they are submitted afresh when this plan is done.
          for (size_t j = k + 1; j < chain.size(); ++j)
            if (!jobs[j].empty()) {
              runProgram({"scancel", jobs[j]});
              jobs[j].clear();
            }
        });
      } catch (...) {
        // Cancelled, or a task that kept failing: the later arrays are not left waiting in the queue.
        for (size_t j = k + 1; j < chain.size(); ++j)
          if (!jobs[j].empty()) runProgram({"scancel", jobs[j]});
        throw;
      }
      if (chain[k].on_finished) chain[k].on_finished();
    }
  }

 private:
  fs::path writeScript(const Project& project, const TaskPlan& plan) const {
    const fs::path dir = taskDir(project, plan.stage);
    fs::create_directories(dir / "logs");
    const fs::path script = dir / "slurm.sh";
    writeTextAtomic(script, jobScript(project, plan));
    fs::permissions(script, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read, fs::perm_options::replace);
    return script;
  }

  static void recordJob(const Project& project, const TaskPlan& plan, const std::string& job) {
    writeTextAtomic(taskDir(project, plan.stage) / "slurm_job", job + " " + taskFingerprint(plan, plan.count) + "\n");
  }

  // A run of this same plan whose jobs are still in the queue (the project was closed, or the
  // program that submitted them was killed): its job, to follow instead of submitting again.
  static std::string followable(const Project& project, const TaskPlan& plan) {
    const fs::path job_file = taskDir(project, plan.stage) / "slurm_job";
    if (!fs::exists(job_file)) return "";
    std::istringstream in(readTextFile(job_file));
    std::string id, fp;
    in >> id >> fp;
    if (id.empty() || activeTasks(id).empty()) return "";
    if (fp == taskFingerprint(plan, plan.count)) {
      logInfo(plan.stage, ": following Slurm job ", id, ", still in the queue from an earlier run");
      return id;
    }
    // Jobs of an earlier plan (other parameters or photos) would read this plan's file.
    runProgram({"scancel", id});
    logInfo(plan.stage, ": cancelled Slurm job ", id, " of an earlier run with other settings");
    return "";
  }

  // Follows the plan's job (when one is queued) until every task is finished, submitting the
  // unfinished ones again up to the retry limit; before each resubmission calls `resubmitting`.
  void follow(const Project& project, const TaskPlan& plan, const std::function<bool(size_t)>& finished, std::string job,
              const Progress& progress, const std::function<void()>& resubmitting) const {
    const fs::path dir = taskDir(project, plan.stage);
    const fs::path script = dir / "slurm.sh";
    const int retries = s_.at("retries").get<int>();
    const auto poll = std::chrono::milliseconds(static_cast<long>(1000 * s_.at("poll_seconds").get<double>()));
    std::map<size_t, int> tries;
    if (!job.empty())
      for (size_t i = 0; i < plan.count; ++i)
        if (!finished(i)) tries[i] = 1;
    while (true) {
      std::vector<size_t> todo;
      for (size_t i = 0; i < plan.count; ++i)
        if (!finished(i)) todo.push_back(i);
      if (todo.empty()) break;
      if (job.empty()) {
        for (size_t i : todo)
          if (tries[i] > retries) {
            const fs::path log = dir / "logs" / ("task_" + std::to_string(i) + ".log");
            const std::string why = lastLine(log);
            std::string advice;
            if (!fs::exists(log))
              // Slurm could not even open the task's log inside the project folder on the node.
              throw Error(plan.stage, "task " + std::to_string(i) + " failed " + std::to_string(tries[i]) +
                                          " times on the cluster without writing its log " + log.string() +
                                          ": the nodes probably cannot see the project folder " + project.dir().string() +
                                          "; it must be on a file system every node shares (/home, /scratch), or run with --executor local. "
                                          "The project is as it was");
            if (why.find("TIME LIMIT") != std::string::npos)
              advice = "; give each task more time (--slurm.time, now " + std::to_string(s_.at("time").get<int>()) +
                       " minutes) or fewer items per task";
            else if (why.find("memory") != std::string::npos || why.find("oom") != std::string::npos)
              advice = "; give each task more memory (--slurm.mem, now " + std::to_string(s_.at("mem").get<int>()) + " MB)";
            throw Error(plan.stage, "task " + std::to_string(i) + " failed " + std::to_string(tries[i]) + " times on the cluster" +
                                        (why.empty() ? std::string() : "; its log " + log.string() + " ends: " + why) + advice +
                                        ". The project is as it was; finished tasks are kept for the next run");
          }
        bool again = false;
        for (size_t i : todo) {
          if (tries[i] > 0) {
            logWarn(plan.stage, ": task ", i, " did not finish on the cluster; submitting it again (try ", tries[i] + 1, ")");
            again = true;
          }
          ++tries[i];
        }
        if (again) resubmitting();
        job = submit(plan, script, todo, "");
        recordJob(project, plan, job);
        logInfo(plan.stage, ": submitted ", todo.size(), " task(s) as Slurm job array ", job);
      }
      // Follow the array until none of its tasks is pending or running.
      // One look at the queue and the tasks' records; true when none of the array is left in the queue.
      const auto look = [&] {
        progress.check();
        const auto states = activeTasks(job);
        // Each task's record read once per look at the queue.
        std::vector<char> fin(plan.count);
        size_t done = 0, running = 0;
        for (size_t i = 0; i < plan.count; ++i) done += (fin[i] = finished(i)) ? 1 : 0;
        for (const auto& [index, state] : states) running += state == "RUNNING" || state == "COMPLETING";
        const size_t pending = states.size() - running;
        size_t failed = 0;  // tasks that did not finish on an earlier try
        for (const auto& [index, n] : tries) failed += n > 1 && !fin[index] ? 1 : 0;
        progress.report(static_cast<double>(done) / plan.count,
                        std::to_string(done) + " of " + std::to_string(plan.count) + " tasks done, " + std::to_string(running) + " running, " +
                            std::to_string(pending) + " pending" + (failed ? ", " + std::to_string(failed) + " failed and submitted again" : "") +
                            " (Slurm job " + job + ")");
        return states.empty();
      };
      while (true) {
        bool gone;
        try {
          gone = look();  // a cancel may come at any point of it (report() throws too), not only at check()
        } catch (const Cancelled&) {
          runProgram({"scancel", job});
          logInfo(plan.stage, ": cancelled Slurm job ", job);
          throw;
        }
        if (gone) break;
        std::this_thread::sleep_for(poll);
      }
      job.clear();
    }
    std::error_code ec;
    fs::remove(dir / "slurm_job", ec);
  }

  std::string jobScript(const Project& project, const TaskPlan& plan) const {
    const std::string proj = shellQuote(project.dir().string());
    std::ostringstream sh;
    sh << "#!/bin/sh\n"
       << "# Written by Parallax: each array task runs one task of the '" << plan.stage << "' stage.\n"
       << "if [ ! -r " << proj << "/project.json ]; then\n"
       << "  echo \"parallax: node $(hostname) cannot read the project folder \"" << proj
       << "\": it must be on a file system every node shares\" >&2\n"
       << "  exit 3\n"
       << "fi\n"
       << "exec " << shellQuote(cliForJobs()) << " -q --threads " << (plan.whole_node ? 0 : s_.at("cpus").get<int>()) << " task " << proj
       << " --stage "
       << shellQuote(plan.stage) << " --index \"$SLURM_ARRAY_TASK_ID\"\n";
    return sh.str();
  }

  // Submits the tasks `todo` of the plan as one array; with `after`, to start only once every task
  // of that job has succeeded (and to be cancelled by Slurm when one of them failed).
  std::string submit(const TaskPlan& plan, const fs::path& script, const std::vector<size_t>& todo, const std::string& after) const {
    std::string array = arrayRanges(todo);
    if (const int k = s_.at("max_running").get<int>(); k > 0) array += "%" + std::to_string(k);
    std::vector<std::string> argv = {"sbatch", "--parsable", "--job-name=parallax-" + plan.stage, "--array=" + array};
    if (plan.whole_node) {
      // A single-machine step: a node of its own, all its cores and memory.
      argv.insert(argv.end(), {"--exclusive", "--mem=0"});
    } else {
      argv.push_back("--cpus-per-task=" + std::to_string(s_.at("cpus").get<int>()));
      argv.push_back("--mem=" + std::to_string(s_.at("mem").get<int>()));
    }
    argv.insert(argv.end(), {"--time=" + std::to_string(s_.at("time").get<int>()), "--open-mode=append",
                             "--output=" + (script.parent_path() / "logs" / "task_%a.log").string()});
    const std::string partition = s_.at("partition").get<std::string>();
    if (!partition.empty()) argv.push_back("--partition=" + partition);
    if (!after.empty()) {
      argv.push_back("--dependency=afterok:" + after);
      argv.push_back("--kill-on-invalid-dep=yes");
    }
    argv.push_back(script.string());
    const ProgramResult r = runProgram(argv);
    const std::string id = firstLine(r.out).substr(0, firstLine(r.out).find(';'));
    if (r.exit_code != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
      throw Error("sbatch", "could not submit the '" + plan.stage + "' tasks: " +
                                (r.err.empty() ? "exit code " + std::to_string(r.exit_code) : firstLine(r.err)) +
                                (partition.empty() ? std::string() : " (partition '" + partition + "')"));
    return id;
  }

  // The array's tasks still pending or running, by array index; empty when all have left the queue.
  static std::map<size_t, std::string> activeTasks(const std::string& job) {
    std::map<size_t, std::string> states;
    const ProgramResult r = runProgram({"squeue", "-h", "-r", "-j", job, "-o", "%K %T"});
    if (r.exit_code != 0) {
      // "Invalid job id specified": the job left the controller's memory, so it is not running.
      if (r.err.find("Invalid job id") != std::string::npos) return states;
      throw Error("squeue", "cannot read the state of Slurm job " + job + ": " + firstLine(r.err));
    }
    std::istringstream in(r.out);
    std::string index, state;
    while (in >> index >> state) {
      const size_t k = std::strtoul(index.c_str(), nullptr, 10);
      if (state != "COMPLETED" && state != "FAILED" && state != "CANCELLED" && state != "TIMEOUT" && state != "OUT_OF_MEMORY" &&
          state != "NODE_FAIL" && state != "PREEMPTED" && state != "BOOT_FAIL" && state != "DEADLINE")
        states[k] = state;
    }
    return states;
  }

  // Cores of the partition's nodes (sinfo's total), 1 when sinfo cannot tell.
  size_t partitionCpus() const {
    std::vector<std::string> argv = {"sinfo", "-h", "-o", "%C"};
    const std::string partition = s_.at("partition").get<std::string>();
    if (!partition.empty()) argv.insert(argv.begin() + 1, "--partition=" + partition);
    const ProgramResult r = runProgram(argv);
    size_t total = 0;
    std::istringstream in(r.out);
    std::string line;
    while (std::getline(in, line)) {  // allocated/idle/other/total
      const auto slash = line.rfind('/');
      if (slash != std::string::npos) total += std::strtoul(line.c_str() + slash + 1, nullptr, 10);
    }
    return r.exit_code == 0 && total > 0 ? total : 1;
  }

  nlohmann::json s_;
};

}  // namespace

std::unique_ptr<Executor> makeSlurmExecutor(const nlohmann::json& settings) { return std::make_unique<SlurmExecutor>(settings); }

}  // namespace parallax
