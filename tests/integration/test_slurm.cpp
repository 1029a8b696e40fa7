// The Slurm executor on a one-node cluster started for the test (packaging/cluster/one-node.sh):
// the same database as the local executor's, tasks run as array jobs (the job-completion log shows
// them), a task cancelled with scancel is submitted again, a cancelled run stops its jobs and the
// next run keeps the finished tasks, and bad settings get clear messages with the project unchanged.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <fstream>
#include <regex>
#include <thread>

#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include "base/atomic_file.h"
#include "base/file_digest.h"
#include "eval/synthetic_scene.h"
#include "project/project.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

std::string contentOf(const fs::path& f) { return fs::exists(f) ? readTextFile(f) : "<missing>"; }

// Array tasks of a job name in the job-completion log.
int arrayTasksLogged(const fs::path& jobcomp, const std::string& name) {
  std::ifstream in(jobcomp);
  std::string line;
  int n = 0;
  while (std::getline(in, line))
    if (line.find("Name=" + name + " ") != std::string::npos && line.find("ArrayTaskId=") != std::string::npos &&
        line.find("JobState=COMPLETED") != std::string::npos)
      ++n;
  return n;
}

// A field's values over the completed jobs of a name in the job-completion log, in the log's order.
std::vector<std::string> completedFields(const fs::path& jobcomp, const std::string& name, const std::string& field) {
  std::ifstream in(jobcomp);
  std::string line;
  std::vector<std::string> values;
  while (std::getline(in, line)) {
    if (line.find("Name=" + name + " ") == std::string::npos || line.find("JobState=COMPLETED") == std::string::npos) continue;
    const size_t at = line.find(" " + field + "=");
    if (at == std::string::npos) continue;
    const size_t from = at + field.size() + 2;
    values.push_back(line.substr(from, line.find(' ', from) - from));
  }
  return values;
}

// The earliest and the latest value of a time field ("SubmitTime", "StartTime", "EndTime", as
// 2026-12-18T06:01:02, which sorts as text) over the completed array tasks of a job name.
std::pair<std::string, std::string> timeSpan(const fs::path& jobcomp, const std::string& name, const std::string& field) {
  const auto values = completedFields(jobcomp, name, field);
  if (values.empty()) return {};
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return {*lo, *hi};
}

// A field of the last completed job of a name ("" when none).
std::string fieldOf(const fs::path& jobcomp, const std::string& name, const std::string& field) {
  const auto values = completedFields(jobcomp, name, field);
  return values.empty() ? "" : values.back();
}

pid_t spawn(const std::string& cmd, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >" + q(log) + " 2>&1").c_str(), (char*)nullptr);
    _exit(127);
  }
  return pid;
}

int waitExit(pid_t pid, int seconds) {
  for (int i = 0; i < seconds * 10; ++i) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

// Waits until `pred` holds (polling), at most `seconds`.
bool waitFor(const std::function<bool()>& pred, int seconds) {
  for (int i = 0; i < seconds * 10; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

std::string pendingTask(const std::string& job_name) {
  std::string out;
  runCommand("squeue -h -r -t PD -n " + job_name + " -o %i", &out);
  std::istringstream in(out);
  std::string id, last;
  while (in >> id) last = id;
  return last;
}

const char* kTables[] = {"keypoints", "descriptors", "matches", "two_view_geometries"};

}  // namespace

class Slurm : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("slurm");
    if (geteuid() != 0) {
      skip_ = "needs root: the one-node test cluster's slurmd runs jobs as their user";
      return;
    }
    if (!haveClient("slurmctld") || !haveClient("sbatch")) {
      skip_ = "Slurm is not installed (packaging/install-deps.sh installs slurm-wlm and munge)";
      return;
    }
    cluster_ = dir_->path() / "cluster";
    std::string out;
    // A port of its own, so that a cluster someone runs on this machine is left alone.
    if (runCommand("SLURM_TEST_PORT=6847 " + std::string(PARALLAX_SOURCE_DIR) + "/packaging/cluster/one-node.sh start " + q(cluster_), &out) != 0) {
      skip_ = "the one-node cluster did not start: " + out;
      started_ = false;
      return;
    }
    started_ = true;
    setenv("SLURM_CONF", (cluster_ / "slurm.conf").c_str(), 1);
    SampleOptions opt;
    opt.views = 16;
    writeSyntheticSample(dir_->path() / "scene", opt, Progress());
    local_ = dir_->path() / "local";
    EXPECT_EQ(runCommand(cliPath() + " -q run --project " + q(local_) + " --images " + q(images()) + " --until sfm", &out), 0) << out;
  }
  static void TearDownTestSuite() {
    if (started_) runCommand(std::string(PARALLAX_SOURCE_DIR) + "/packaging/cluster/one-node.sh stop " + q(cluster_));
    delete dir_;
  }
  void SetUp() override {
    if (!skip_.empty()) {
      if (inCI()) FAIL() << skip_ << " (required in CI)";
      GTEST_SKIP() << skip_;
    }
  }
  static fs::path images() { return dir_->path() / "scene" / "images"; }
  static std::string slurmRun(const fs::path& project, const std::string& until, const std::string& extra = "") {
    return cliPath() + " run --project " + q(project) + " --images " + q(images()) + " --until " + until +
           " --executor slurm --slurm.cpus 1 --slurm.poll_seconds 0.3 " + extra;
  }
  static void expectSameTables(const fs::path& project, size_t tables) {
    for (size_t t = 0; t < tables; ++t)
      EXPECT_EQ(tableDigest(project / "database.db", kTables[t]), tableDigest(local_ / "database.db", kTables[t])) << kTables[t];
  }

  static TempDir* dir_;
  static fs::path cluster_, local_;
  static std::string skip_;
  static bool started_;
};

TempDir* Slurm::dir_ = nullptr;
fs::path Slurm::cluster_, Slurm::local_;
std::string Slurm::skip_;
bool Slurm::started_ = false;

TEST_F(Slurm, SameModelAsLocalWithTasksRunAsArrayJobs) {
  const fs::path p = dir_->path() / "slurm";
  std::string out;
  ASSERT_EQ(runCommand(slurmRun(p, "sfm", "--slurm.images_per_task 3 --slurm.pairs_per_task 25"), &out), 0) << out;
  EXPECT_NE(out.find("as Slurm job array"), std::string::npos) << out;
  expectSameTables(p, 4);
  // The sparse model made from them: the same cameras and points as the local run's.
  for (const char* f : {"cameras.txt", "images.txt", "points3D.txt"})
    EXPECT_EQ(contentOf(p / "sparse" / f), contentOf(local_ / "sparse" / f)) << f;
  // 16 photos in tasks of 3: 6 array tasks; 120 pairs in tasks of 25: 5.
  EXPECT_EQ(arrayTasksLogged(cluster_ / "jobcomp.log", "parallax-features"), 6);
  EXPECT_EQ(arrayTasksLogged(cluster_ / "jobcomp.log", "parallax-match"), 5);
  // The mapper, a single-machine step, as a job of its own on a whole node (every core, where a
  // features task asked for one).
  EXPECT_EQ(arrayTasksLogged(cluster_ / "jobcomp.log", "parallax-sfm"), 1);
  EXPECT_EQ(fieldOf(cluster_ / "jobcomp.log", "parallax-features", "ProcCnt"), "1");
  EXPECT_EQ(fieldOf(cluster_ / "jobcomp.log", "parallax-sfm", "ProcCnt"), std::to_string(std::thread::hardware_concurrency()));
  EXPECT_FALSE(fs::exists(p / "tasks")) << "the task outputs are removed once merged";
  const Project proj = Project::open(p);
  EXPECT_EQ(proj.executor.value("type", ""), "slurm");
  EXPECT_EQ(proj.stages.at("match").summary.value("verified_pairs", 0), Project::open(local_).stages.at("match").summary.value("verified_pairs", -1));
}

TEST_F(Slurm, RealPhotosGetTheSameMatchesAsLocal) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  const fs::path here = dir_->path() / "kermit-local", there = dir_->path() / "kermit-slurm";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(here) + " --images " + q(kermit) + " --until match", &out), 0) << out;
  ASSERT_EQ(runCommand(cliPath() + " run --project " + q(there) + " --images " + q(kermit) +
                           " --until match --executor slurm --slurm.cpus 1 --slurm.poll_seconds 0.3",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("as Slurm job array"), std::string::npos) << out;
  for (const char* t : kTables) {
    EXPECT_EQ(tableDigest(there / "database.db", t), tableDigest(here / "database.db", t)) << t;
    EXPECT_NE(tableDigest(there / "database.db", t).rfind("0 rows", 0), 0u) << t << " is empty";
  }
}

TEST_F(Slurm, TaskCancelledWithScancelIsSubmittedAgain) {
  const fs::path p = dir_->path() / "resubmit";
  const fs::path log = dir_->path() / "resubmit.log";
  // One array task at a time, so that later ones wait in the queue where scancel finds them.
  const pid_t pid = spawn(slurmRun(p, "features", "--slurm.images_per_task 2 --slurm.max_running 1"), log);
  std::string victim;
  ASSERT_TRUE(waitFor([&] { return !(victim = pendingTask("parallax-features")).empty(); }, 60)) << contentOf(log);
  std::string out;
  ASSERT_EQ(runCommand("scancel " + victim, &out), 0) << out;
  ASSERT_EQ(waitExit(pid, 300), 0) << contentOf(log);
  const std::string printed = contentOf(log);
  EXPECT_NE(printed.find("did not finish on the cluster; submitting it again"), std::string::npos) << "cancelled " << victim << "\n" << printed;
  expectSameTables(p, 2);
}

TEST_F(Slurm, CancelStopsTheJobsAndTheNextRunKeepsFinishedTasks) {
  const fs::path p = dir_->path() / "cancel";
  const fs::path log = dir_->path() / "cancel.log";
  const pid_t pid = spawn(slurmRun(p, "features", "--slurm.images_per_task 2 --slurm.max_running 1"), log);
  ASSERT_TRUE(waitFor([&] { return fs::exists(p / "tasks" / "features" / "task_0.done"); }, 120)) << contentOf(log);
  kill(pid, SIGINT);
  EXPECT_EQ(waitExit(pid, 60), 130) << contentOf(log);
  EXPECT_NE(contentOf(log).find("cancelled Slurm job"), std::string::npos) << contentOf(log);
  // No job of the cancelled run is left in the queue, and the stage is not recorded as done.
  EXPECT_TRUE(waitFor([] { std::string o; runCommand("squeue -h -n parallax-features", &o); return o.empty(); }, 30));
  EXPECT_NE(Project::open(p).stages["features"].status, "done");
  std::string out;
  ASSERT_EQ(runCommand(slurmRun(p, "features", "--slurm.images_per_task 2"), &out), 0) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("features: [1-7] of 8 tasks already done, kept"))) << out;
  expectSameTables(p, 2);
}

TEST_F(Slurm, AKilledRunIsFollowedAgainInsteadOfSubmittedTwice) {
  const fs::path p = dir_->path() / "reconnect";
  const fs::path log = dir_->path() / "reconnect.log";
  const pid_t pid = spawn(slurmRun(p, "features", "--slurm.images_per_task 2 --slurm.max_running 1"), log);
  ASSERT_TRUE(waitFor([&] { return fs::exists(p / "tasks" / "features" / "task_0.done"); }, 120)) << contentOf(log);
  // The submitting program dies (a closed laptop lid, a lost ssh session); its jobs stay queued.
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  std::string queued;
  runCommand("squeue -h -r -n parallax-features -o %i", &queued);
  ASSERT_FALSE(queued.empty()) << "the array should still be in the queue";
  std::string out;
  ASSERT_EQ(runCommand(slurmRun(p, "features", "--slurm.images_per_task 2 --slurm.max_running 1"), &out), 0) << out;
  EXPECT_NE(out.find("following Slurm job"), std::string::npos) << out;
  EXPECT_EQ(out.find("as Slurm job array"), std::string::npos) << "nothing submitted again:\n" << out;
  expectSameTables(p, 2);
}

TEST_F(Slurm, TasksThatKeepFailingStopTheStageWithTheirLogAndARerunFinishes) {
  const fs::path p = dir_->path() / "failing";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(p) + " --images " + q(images()) + " --until import", &out), 0) << out;
  const std::string before = contentOf(p / "project.json");
  // The jobs run a program that fails (as a broken installation on the nodes would).
  const fs::path broken = dir_->path() / "broken-cli";
  writeTextAtomic(broken, "#!/bin/sh\necho \"simulated failure on $(hostname)\" >&2\nexit 1\n");
  fs::permissions(broken, fs::perms::owner_all);
  EXPECT_EQ(runCommand("PARALLAX_CLI=" + q(broken) + " " + slurmRun(p, "features", "--slurm.retries 1"), &out), 1) << out;
  EXPECT_NE(out.find("submitting it again (try 2)"), std::string::npos) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("task [0-9]+ failed 2 times on the cluster; its log .*task_[0-9]+\\.log ends: simulated failure")))
      << out;
  EXPECT_EQ(contentOf(p / "project.json"), before) << "the project is as it was";
  ASSERT_EQ(runCommand(slurmRun(p, "features"), &out), 0) << out;
  expectSameTables(p, 2);
}

TEST_F(Slurm, AProjectFolderTheNodesCannotSeeIsNamed) {
  // The project on a file system only the submitting program sees: a tmpfs mounted in a mount
  // namespace of its own (unshare -m), as a laptop's local disk is to a cluster's nodes.
  const fs::path p = dir_->path() / "private";
  fs::create_directories(p);
  std::string out;
  if (runCommand("unshare -m true", &out) != 0) GTEST_SKIP() << "unshare -m is not permitted here: " << out;
  const std::string inside = "mount -t tmpfs none " + q(p) + " && " + cliPath() + " -q run --project " + q(p / "proj") + " --images " +
                             q(images()) + " --until import && " + slurmRun(p / "proj", "features", "--slurm.retries 0");
  EXPECT_EQ(runCommand("unshare -m sh -c \"" + inside + "\"", &out), 1) << out;
  EXPECT_NE(out.find("the nodes probably cannot see the project folder " + (p / "proj").string()), std::string::npos) << out;
  EXPECT_NE(out.find("a file system every node shares"), std::string::npos) << out;
  EXPECT_TRUE(fs::is_empty(p)) << "nothing written where the nodes look";
}

TEST_F(Slurm, BadSettingsGetClearMessagesAndLeaveTheProjectAsItWas) {
  const fs::path p = dir_->path() / "bad";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(p) + " --images " + q(images()) + " --until import", &out), 0) << out;
  const std::string before = contentOf(p / "project.json");
  EXPECT_EQ(runCommand(slurmRun(p, "features", "--slurm.partition nosuch"), &out), 1) << out;
  EXPECT_NE(out.find("sbatch: could not submit the 'features' tasks"), std::string::npos) << out;
  EXPECT_NE(out.find("partition"), std::string::npos) << out;
  EXPECT_EQ(contentOf(p / "project.json"), before);
  // No Slurm client on PATH.
  EXPECT_EQ(runCommand("env PATH=/nonexistent " + slurmRun(p, "features"), &out), 1) << out;
  EXPECT_NE(out.find("sbatch not found on PATH"), std::string::npos) << out;
  EXPECT_EQ(contentOf(p / "project.json"), before);
  // A setting outside its range is refused before any work.
  EXPECT_EQ(runCommand(slurmRun(p, "features", "--slurm.cpus 0"), &out), 2) << out;
  EXPECT_NE(out.find("--slurm.cpus"), std::string::npos) << out;
  EXPECT_EQ(runCommand(cliPath() + " features " + q(p) + " --executor cloud", &out), 1) << out;
  EXPECT_NE(out.find("--executor cloud: unknown (use local or slurm)"), std::string::npos) << out;
  EXPECT_EQ(contentOf(p / "project.json"), before);
}

TEST_F(Slurm, DenseMeshAndTextureRunAsJobsWithTheLocalResults) {
  const fs::path here = dir_->path() / "dense-local", there = dir_->path() / "dense-slurm";
  fs::copy(local_, here, fs::copy_options::recursive);
  fs::copy(local_, there, fs::copy_options::recursive);
  const std::string small = " --dense.max_image_size 240 --dense.iterations 2";
  const std::string blocks = " --slurm.views_per_task 3";  // 16 views: 6 tasks per phase
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(here) + " --until dense" + small, &out), 0) << out;
  ASSERT_EQ(runCommand(slurmRun(there, "dense", small + blocks), &out), 0) << out;
  EXPECT_NE(out.find("dense.photometric: submitted 6 task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_NE(out.find("dense.geometric: submitted 6 task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_NE(out.find("dense.fusion: submitted 1 task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_NE(out.find(" (to start when job "), std::string::npos) << "the geometric array queued after the photometric one:\n" << out;
  // Every block of 3 views was an array task of its phase, on the cluster's node.
  const fs::path jobcomp = cluster_ / "jobcomp.log";
  EXPECT_EQ(arrayTasksLogged(jobcomp, "parallax-dense.photometric"), 6);
  EXPECT_EQ(arrayTasksLogged(jobcomp, "parallax-dense.geometric"), 6);
  // The geometric array was in the queue before the photometric one was done (--dependency=afterok),
  // and none of its tasks started before the last photometric task ended.
  const auto photometric_end = timeSpan(jobcomp, "parallax-dense.photometric", "EndTime");
  const auto geometric_submit = timeSpan(jobcomp, "parallax-dense.geometric", "SubmitTime");
  const auto geometric_start = timeSpan(jobcomp, "parallax-dense.geometric", "StartTime");
  ASSERT_FALSE(photometric_end.second.empty() || geometric_submit.first.empty() || geometric_start.first.empty()) << contentOf(jobcomp);
  EXPECT_LT(geometric_submit.first, photometric_end.second) << "submitted when the photometric array ended";
  EXPECT_GE(geometric_start.first, photometric_end.second) << "a geometric task started before the photometric maps were all there";
  // The fusion, which holds every map at once, as one job on a whole node, after the geometric maps.
  EXPECT_EQ(arrayTasksLogged(jobcomp, "parallax-dense.fusion"), 1);
  EXPECT_EQ(fieldOf(jobcomp, "parallax-dense.fusion", "ProcCnt"), std::to_string(std::thread::hardware_concurrency()));
  const auto geometric_end = timeSpan(jobcomp, "parallax-dense.geometric", "EndTime");
  const auto fusion_start = timeSpan(jobcomp, "parallax-dense.fusion", "StartTime");
  ASSERT_FALSE(fusion_start.first.empty()) << contentOf(jobcomp);
  EXPECT_GE(fusion_start.first, geometric_end.second) << "the fusion started before the geometric maps were all there";
  // The same maps, to the bit, and so the same fused cloud.
  size_t maps = 0;
  for (const auto& e : fs::directory_iterator(here / "dense" / "stereo" / "depth_maps")) {
    const fs::path other = there / "dense" / "stereo" / "depth_maps" / e.path().filename();
    EXPECT_EQ(hashFileContent(e.path()), fs::exists(other) ? hashFileContent(other) : "missing") << e.path().filename();
    ++maps;
  }
  EXPECT_EQ(maps, 32u) << "16 photometric and 16 geometric maps";
  EXPECT_EQ(hashFileContent(there / "dense" / "fused.ply"), hashFileContent(here / "dense" / "fused.ply"));
  EXPECT_GT(Project::open(there).stages.at("dense").summary.value("points", 0), 10000);
  EXPECT_FALSE(fs::exists(there / "tasks")) << "the phases' plans are removed once the cloud is fused";
  // On to the textured model, on a copy of the same hole-filled mesh (meshing is not the same to
  // the bit from run to run): texture's data term (the faces each photo sees) as one array, the
  // layout as one job, then the atlas pages (small ones here: several) as another array, a page per
  // array task.
  const fs::path textured = dir_->path() / "texture-slurm";
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(here) + " --until holes --mesh.depth 7", &out), 0) << out;
  // The Poisson solver, a single-machine step, as one job on a whole node; its surface is the
  // local one within the solver's run-to-run differences (threaded sums).
  ASSERT_EQ(runCommand(slurmRun(there, "mesh", small + " --mesh.depth 7"), &out), 0) << out;
  EXPECT_NE(out.find("mesh: submitted 1 task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_EQ(arrayTasksLogged(jobcomp, "parallax-mesh"), 1);
  EXPECT_EQ(fieldOf(jobcomp, "parallax-mesh", "ProcCnt"), std::to_string(std::thread::hardware_concurrency()));
  const nlohmann::json mesh_here = Project::open(here).stages.at("mesh").summary, mesh_there = Project::open(there).stages.at("mesh").summary;
  for (const char* k : {"vertices", "faces"})
    EXPECT_NEAR(mesh_there.at(k).get<double>(), mesh_here.at(k).get<double>(), 0.005 * mesh_here.at(k).get<double>()) << k;
  EXPECT_GT(mesh_there.at("faces").get<int>(), 10000);
  EXPECT_FALSE(fs::exists(there / "tasks"));
  fs::copy(here, textured, fs::copy_options::recursive);
  const std::string pages = " --texture.max_page_size 256";  // the photos are 240 px here
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(here) + " --until texture" + pages, &out), 0) << out;
  const int page_count = Project::open(here).stages.at("texture").summary.at("pages").get<int>();
  ASSERT_GE(page_count, 2);
  ASSERT_EQ(runCommand(slurmRun(textured, "texture", blocks + pages), &out), 0) << out;
  EXPECT_NE(out.find("texture.visibility: submitted 6 task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_NE(out.find("texture.pages: submitted " + std::to_string(page_count) + " task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_EQ(arrayTasksLogged(cluster_ / "jobcomp.log", "parallax-texture.visibility"), 6);
  EXPECT_EQ(arrayTasksLogged(cluster_ / "jobcomp.log", "parallax-texture.pages"), page_count);
  // Between them the layout (a photo per face, charts, pages, seams: the whole mesh at once) as one
  // job on a whole node, queued behind the visibility array.
  EXPECT_NE(out.find("texture.layout: submitted 1 task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_EQ(arrayTasksLogged(jobcomp, "parallax-texture.layout"), 1);
  EXPECT_EQ(fieldOf(jobcomp, "parallax-texture.layout", "ProcCnt"), std::to_string(std::thread::hardware_concurrency()));
  EXPECT_GE(timeSpan(jobcomp, "parallax-texture.layout", "StartTime").first, timeSpan(jobcomp, "parallax-texture.visibility", "EndTime").second);
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(here / "texture")) {
    const fs::path other = textured / "texture" / e.path().filename();
    EXPECT_EQ(hashFileContent(e.path()), fs::exists(other) ? hashFileContent(other) : "missing") << e.path().filename();
    ++files;
  }
  EXPECT_EQ(files, size_t(page_count) + 1) << "model.ply and the texture pages";
  std::cout << "[ MEASURED ] texture on the cluster: 6 visibility and " << page_count << " page array tasks, " << files
            << " files compared with the local run's\n";
  EXPECT_FALSE(fs::exists(textured / "tasks"));
}

TEST_F(Slurm, PmvsViewClustersRunAsArrayTasksWithTheLocalResult) {
  const fs::path here = dir_->path() / "pmvs-local", there = dir_->path() / "pmvs-slurm";
  fs::copy(local_, here, fs::copy_options::recursive);
  fs::copy(local_, there, fs::copy_options::recursive);
  const std::string pmvs = " --dense.method pmvs --dense.max_image_size 240 --dense.max_cluster_views 6";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(here) + " --until dense" + pmvs, &out), 0) << out;
  ASSERT_EQ(runCommand(slurmRun(there, "dense", pmvs), &out), 0) << out;
  const int clusters = Project::open(here).stages.at("dense").summary.at("pmvs").at("clusters").get<int>();
  ASSERT_GE(clusters, 3) << "16 views in clusters of at most 6";
  // A cluster per array task, on the cluster's node.
  EXPECT_NE(out.find("dense.pmvs: submitted " + std::to_string(clusters) + " task(s) as Slurm job array"), std::string::npos) << out;
  EXPECT_EQ(arrayTasksLogged(cluster_ / "jobcomp.log", "parallax-dense.pmvs"), clusters);
  // The same patches, cluster by cluster and merged, and the same cloud.
  for (int k = 0; k < clusters; ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "cluster_%03d.patch", k);
    const fs::path a = here / "dense" / "clusters" / name, b = there / "dense" / "clusters" / name;
    EXPECT_EQ(hashFileContent(a), fs::exists(b) ? hashFileContent(b) : "missing") << name;
  }
  EXPECT_EQ(hashFileContent(there / "dense" / "patches.patch"), hashFileContent(here / "dense" / "patches.patch"));
  EXPECT_EQ(hashFileContent(there / "dense" / "fused.ply"), hashFileContent(here / "dense" / "fused.ply"));
  EXPECT_GT(Project::open(there).stages.at("dense").summary.value("points", 0), 5000);
  EXPECT_FALSE(fs::exists(there / "tasks"));
}

TEST_F(Slurm, AFailedPhotometricTaskIsSubmittedAgainBeforeTheGeometricPhase) {
  const fs::path here = dir_->path() / "chain-local", there = dir_->path() / "chain-slurm";
  const fs::path log = dir_->path() / "chain.log";
  fs::copy(local_, here, fs::copy_options::recursive);
  fs::copy(local_, there, fs::copy_options::recursive);
  const std::string small = " --dense.max_image_size 200 --dense.iterations 1";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(here) + " --until dense" + small, &out), 0) << out;
  // One array task at a time, so that later photometric tasks wait in the queue where scancel
  // finds them, with the geometric array queued behind them.
  const pid_t pid = spawn(slurmRun(there, "dense", small + " --slurm.views_per_task 4 --slurm.max_running 1"), log);
  std::string victim;
  ASSERT_TRUE(waitFor([&] { return !(victim = pendingTask("parallax-dense.photometric")).empty(); }, 60)) << contentOf(log);
  ASSERT_EQ(runCommand("scancel " + victim, &out), 0) << out;
  ASSERT_EQ(waitExit(pid, 300), 0) << contentOf(log);
  const std::string printed = contentOf(log);
  if (std::getenv("SHOW_CHAIN_LOG")) std::cout << printed;
  EXPECT_NE(printed.find("dense.photometric: task"), std::string::npos) << "cancelled " << victim << "\n" << printed;
  EXPECT_NE(printed.find("did not finish on the cluster; submitting it again"), std::string::npos) << printed;
  // The geometric array queued at the start could never run (its dependency failed); it was
  // submitted again once every photometric map was there, and not counted as a failure.
  EXPECT_NE(printed.find(" (to start when job "), std::string::npos) << printed;
  EXPECT_EQ(printed.find("dense.geometric: task"), std::string::npos) << printed;
  size_t geometric_submissions = 0;
  for (size_t at = 0; (at = printed.find("dense.geometric: submitted 4 task(s)", at)) != std::string::npos; ++at) ++geometric_submissions;
  EXPECT_EQ(geometric_submissions, 2u) << printed;
  EXPECT_GE(arrayTasksLogged(cluster_ / "jobcomp.log", "parallax-dense.geometric"), 4);
  EXPECT_EQ(hashFileContent(there / "dense" / "fused.ply"), hashFileContent(here / "dense" / "fused.ply"));
  EXPECT_FALSE(fs::exists(there / "tasks"));
}

TEST_F(Slurm, ATaskOutOfItsTimeLimitIsNamedWithAdviceAndARerunFinishes) {
  const fs::path p = dir_->path() / "timelimit";
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " -q run --project " + q(p) + " --images " + q(images()) + " --until import", &out), 0) << out;
  const std::string before = contentOf(p / "project.json");
  // Jobs that would run far past their limit (Slurm's limits are whole minutes: one minute here).
  const fs::path slow = dir_->path() / "slow-cli";
  writeTextAtomic(slow, "#!/bin/sh\nsleep 600\n");
  fs::permissions(slow, fs::perms::owner_all);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(runCommand("PARALLAX_CLI=" + q(slow) + " " + slurmRun(p, "features", "--slurm.time 1 --slurm.retries 0 --slurm.images_per_task 100"), &out),
            1)
      << out;
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(waited, 300) << "Slurm should have ended the job after its minute";
  EXPECT_NE(out.find("TIME LIMIT"), std::string::npos) << out;
  EXPECT_NE(out.find("give each task more time (--slurm.time, now 1 minutes)"), std::string::npos) << out;
  EXPECT_EQ(contentOf(p / "project.json"), before) << "the project is as it was";
  ASSERT_EQ(runCommand(slurmRun(p, "features"), &out), 0) << out;
  expectSameTables(p, 2);
}
