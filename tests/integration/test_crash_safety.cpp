// Crash safety on the built-in sample: each stage, import to export, killed (SIGKILL) at seeded
// random moments, then rerun: nothing that claims to be up to date differs from an uninterrupted
// run, the rerun ends with the very same artifacts (the mesh: the same measures, its solver is not
// bit-reproducible) and no temporary files. One writer per project, a stale lock taken
// over, and `parallax-cli check` telling damage and what a rerun would redo.
#include <gtest/gtest.h>

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <random>
#include <thread>

#include "base/atomic_file.h"
#include "base/file_digest.h"
#include "base/hash.h"
#include "eval/synthetic_scene.h"
#include "io/ply_mesh.h"
#include "mesh/triangle_mesh.h"
#include "project/project_lock.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {

// Every file of a stage's folder (recursively), hashed; summary.json is left out (it holds the
// run's times) and so are hidden caches.
std::map<std::string, std::string> folderDigest(const fs::path& dir) {
  std::map<std::string, std::string> a;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!it->is_regular_file() || name == "summary.json" || name[0] == '.') continue;
    a[fs::relative(it->path(), dir).string()] = hashFileContent(it->path());
  }
  if (a.empty()) a[dir.filename().string()] = "<missing>";
  return a;
}

// What each stage made, in a form that compares equal across identical runs.
std::map<std::string, std::string> artifactsOf(const fs::path& proj, const std::string& stage) {
  std::map<std::string, std::string> a;
  const fs::path db = proj / "database.db";
  if (stage == "import") {
    for (const char* t : {"cameras", "images"}) a[t] = tableDigest(db, t);
  } else if (stage == "features") {
    for (const char* t : {"keypoints", "descriptors"}) a[t] = tableDigest(db, t);
  } else if (stage == "match") {
    for (const char* t : {"matches", "two_view_geometries"}) a[t] = tableDigest(db, t);
  } else if (stage == "sfm") {
    a = folderDigest(proj / "sparse");
  } else if (stage == "dense") {
    // The cloud and the cameras it was made with; the depth maps beside them are a cache the stage
    // resumes from, not a result.
    a = folderDigest(proj / "dense" / "sparse");
    a["fused.ply"] = fs::exists(proj / "dense" / "fused.ply") ? hashFileContent(proj / "dense" / "fused.ply") : "<missing>";
  } else if (stage == "stereo-rig") {
    a = folderDigest(proj / "dense");  // the cloud, the keyframes' cameras and photos
  } else if (stage == "mesh") {
    // Open3D's threaded Poisson solver sums in a varying order: the surface differs run to run in
    // its last digits. Its measures stand for it (compared within a tolerance, see sameResult).
    try {
      const TriangleMesh m = readMeshPly(proj / "mesh" / "mesh.ply");
      const MeshTopology t = analyseTopology(m);
      a["vertices"] = std::to_string(m.vertices.size());
      a["faces"] = std::to_string(m.faces.size());
      a["holes"] = std::to_string(t.boundary_loops);
    } catch (const std::exception& e) {
      a["mesh.ply"] = std::string("<unreadable: ") + e.what() + ">";
    }
  } else if (stage == "holes") {
    for (const char* f : {"holes.json", "mesh_filled.ply"})
      a[f] = fs::exists(proj / "mesh" / f) ? hashFileContent(proj / "mesh" / f) : "<missing>";
  } else if (stage == "texture") {
    a = folderDigest(proj / "texture");
  } else if (stage == "export") {
    a = folderDigest(proj / "export");
  }
  return a;
}

// Equal artifacts, exactly; the mesh's counts within half a percent (and its holes within two).
bool sameResult(const std::string& stage, const std::map<std::string, std::string>& got,
                const std::map<std::string, std::string>& want) {
  if (stage != "mesh" || got.size() != want.size() || !got.count("faces")) return got == want;
  for (const auto& [k, v] : want) {
    const double g = std::stod(got.at(k)), w = std::stod(v);
    if (std::abs(g - w) > (k == "holes" ? 2.0 : 0.005 * w)) return false;
  }
  return true;
}

std::string describe(const std::map<std::string, std::string>& a) {
  std::string s;
  for (const auto& [k, v] : a) s += k + "=" + v + " ";
  return s;
}

// A stage's summary without what only describes the run: its times, its memory, what it reused.
std::string summaryWithoutTimes(nlohmann::json j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      const std::string& k = it.key();
      if (k.find("seconds") != std::string::npos || k.find("peak_memory") != std::string::npos || k.find("reused") != std::string::npos ||
          k == "ms")
        it = j.erase(it);
      else {
        it.value() = nlohmann::json::parse(summaryWithoutTimes(it.value()));
        ++it;
      }
    }
  }
  return j.dump();
}

const std::vector<std::string> kSparse = {"import", "features", "match", "sfm"};
const std::vector<std::string> kSurface = {"import", "features", "match", "sfm", "dense", "mesh", "holes", "texture", "export"};

size_t leftovers(const fs::path& dir) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    n += name.find(".tmp-") != std::string::npos || name.find(".staged") != std::string::npos ||
         (name.size() > 4 && name.compare(name.size() - 4, 4, ".old") == 0);
  }
  return n;
}

// Starts `cmd` in its own process; returns its pid.
pid_t spawn(const std::string& cmd) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), (char*)nullptr);
    _exit(127);
  }
  return pid;
}

// A finished project to copy: its stages, and what each made.
struct Reference {
  fs::path dir;
  std::vector<std::string> stages;
  std::map<std::string, std::map<std::string, std::string>> artifacts;
};

class CrashSafety : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("crash");
    SampleOptions opt;
    opt.views = 12;  // a smaller ring: every kill and rerun costs seconds, not tens
    writeSyntheticSample(dir_->path() / "scene", opt, Progress());
    sparse_.dir = dir_->path() / "reference";
    sparse_.stages = kSparse;
    std::string out;
    ASSERT_EQ(runCommand(cliPath() + " run --project " + sparse_.dir.string() + " --images " +
                             (dir_->path() / "scene" / "images").string() + " --until sfm -q",
                         &out),
              0)
        << out;
    for (const auto& s : kSparse) sparse_.artifacts[s] = artifactsOf(sparse_.dir, s);
  }
  static void TearDownTestSuite() { delete dir_; }

  // A stereo-rig project of the first 8 KITTI frames, run through stereo-rig (empty without the data set).
  static const Reference& stereo() {
    if (stereo_.dir.empty()) {
      const fs::path k = requireDataset("kitti_odometry_06_stereo");
      if (k.empty()) return stereo_;
      const fs::path seq = dir_->path() / "kitti8";
      copyKittiFrames(k, seq, 8);
      const fs::path dir = dir_->path() / "reference-stereo";
      std::string out;
      EXPECT_EQ(runCommand(cliPath() + " import-stereo " + dir.string() + " --left " + (seq / "l").string() + " --right " +
                               (seq / "r").string() + " --calib " + (seq / "calib.txt").string() + " --poses " + (seq / "poses.txt").string() +
                               " -q && " + cliPath() + " run --project " + dir.string() + " --until stereo-rig -q --threads 2",
                           &out),
                0)
          << out;
      stereo_.stages = {"import", "features", "match", "sfm", "stereo-rig"};
      for (const auto& s : stereo_.stages) stereo_.artifacts[s] = artifactsOf(dir, s);
      stereo_.dir = dir;
    }
    return stereo_;
  }

  // The sparse reference carried on to an exported model, made the first time a surface stage
  // asks. Small on purpose (dense at 240 px, 2 rounds; a depth-7 mesh): a trial reruns a stage in full.
  static const Reference& surface() {
    if (surface_.dir.empty()) {
      const fs::path dir = dir_->path() / "reference-surface";
      fs::copy(sparse_.dir, dir, fs::copy_options::recursive);
      std::string out;
      EXPECT_EQ(runCommand(cliPath() + " run --project " + dir.string() +
                               " --until export -q --threads 2 --dense.max_image_size 240 --dense.iterations 2 --mesh.depth 7",
                           &out),
                0)
          << out;
      surface_.stages = kSurface;
      for (const auto& s : kSurface) surface_.artifacts[s] = artifactsOf(dir, s);
      surface_.dir = dir;
    }
    return surface_;
  }

  // `kills` kills of `stage` forced to rerun on a copy of the reference project (runs that end
  // before their kill moment are checked the same way but do not count).
  void killHarness(const Reference& ref, const std::string& stage, int kills, unsigned seed) {
    ASSERT_FALSE(ref.dir.empty());
    const fs::path proj = dir_->path() / ("killed-" + stage);
    fs::remove_all(proj);
    fs::copy(ref.dir, proj, fs::copy_options::recursive);
    // The stages up to this one: the rerun's work, and what is compared.
    const std::vector<std::string> chain(ref.stages.begin(), std::find(ref.stages.begin(), ref.stages.end(), stage) + 1);
    const std::string force = cliPath() + " " + stage + " " + proj.string() + " --force -q --threads 2";
    // Half the trials start as if the stage had never run (a kill leaves it all to do), half force
    // a rerun over its finished result. Dense's depth maps and its fusion's record, a cache it
    // resumes from, are cleared first, so that kills land in their computation.
    auto prepare = [&](bool fresh) {
      if (stage == "dense") {
        fs::remove_all(proj / "dense" / "stereo" / "depth_maps");
        fs::remove_all(proj / "dense" / "stereo" / "normal_maps");
        fs::remove(proj / "dense" / ".tasks" / "fusion.json");
      }
      if (fresh) {  // never run, with the parameters a user set for it
        Project p = Project::open(proj);
        StageRecord never;
        never.params = p.stages[stage].params;
        p.stages[stage] = never;
        p.save();
      }
    };
    // How long an uninterrupted forced run takes, start-up and project save included: the fastest
    // of three (the first is often slowed by a cold cache, and a window set by it lets most
    // short runs finish before their kill moment).
    std::string out;
    double full_ms = 1e30;
    for (int i = 0; i < 3; ++i) {
      prepare(true);
      const auto t0 = std::chrono::steady_clock::now();
      ASSERT_EQ(runCommand(force, &out), 0) << out;
      full_ms = std::min(full_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    const double measured_ms = full_ms;
    std::mt19937 rng(seed);
    int killed = 0, finished_first = 0, reruns_that_redid = 0, identical = 0;
    const Project reference = Project::open(ref.dir);
    Pipeline pipeline;
    int trial = 0;
    for (; killed < kills && trial < 3 * kills; ++trial) {
      // Both kinds of start meet both kinds of kill moment: trials 0, 1, 2, 3 are first run early,
      // first run late, rerun early, rerun late, and so on.
      const bool fresh = trial % 4 < 2;
      // Half the kills anywhere in the run, half in its last quarter, where the results are
      // written, renamed into place and recorded (the moments a kill does the most harm).
      std::uniform_real_distribution<double> anywhere(0.0, full_ms), late(0.75 * full_ms, full_ms);
      const int delay_ms = static_cast<int>(trial % 2 ? late(rng) : anywhere(rng));
      prepare(fresh);
      const pid_t pid = spawn(force);
      ASSERT_GT(pid, 0);
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        ++finished_first;
        full_ms *= 0.9;  // this machine runs it faster now: aim the next kills earlier
      } else {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        ++killed;
      }
      const std::string when_s = stage + (fresh ? " (first run)" : " (forced over its result)") + " killed after " +
                                 std::to_string(delay_ms) + " ms (trial " + std::to_string(trial) + ")";
      // Whatever the moment, project.json is whole, and a stage that it says is up to date holds
      // exactly what an uninterrupted run made.
      Project p;
      ASSERT_NO_THROW(p = Project::open(proj)) << when_s;
      bool all_current = true;
      for (const auto& s : chain) {
        const bool current = pipeline.whyRerun(p, s).empty();
        all_current = all_current && current;
        if (current)
          EXPECT_TRUE(sameResult(s, artifactsOf(proj, s), ref.artifacts.at(s)))
              << when_s << ": " << s << " claims up to date\n" << describe(artifactsOf(proj, s)) << "\n" << describe(ref.artifacts.at(s));
      }
      // The rerun redoes what the kill interrupted and ends as the uninterrupted run did.
      ASSERT_EQ(runCommand(cliPath() + " run --project " + proj.string() + " --until " + stage + " -q --threads 2", &out), 0)
          << when_s << "\n" << out;
      reruns_that_redid += all_current ? 0 : 1;
      const Project after = Project::open(proj);
      bool same = true;
      for (const auto& s : chain) {
        EXPECT_EQ(pipeline.whyRerun(after, s, Pipeline::Verify::Full), "") << when_s << ": " << s;
        const bool same_artifacts = sameResult(s, artifactsOf(proj, s), ref.artifacts.at(s));
        // The mesh's summary holds its counts, compared above within their tolerance.
        const bool same_summary = s == "mesh" || summaryWithoutTimes(after.stages.at(s).summary) ==
                                                     summaryWithoutTimes(reference.stages.at(s).summary);
        EXPECT_TRUE(same_artifacts) << when_s << ": " << s << " after the rerun";
        EXPECT_TRUE(same_summary) << when_s << ": " << s << "\n" << after.stages.at(s).summary.dump() << "\n"
                                  << reference.stages.at(s).summary.dump();
        same = same && same_artifacts && same_summary;
      }
      identical += same ? 1 : 0;
      EXPECT_EQ(leftovers(proj), 0u) << when_s;
      EXPECT_EQ(ProjectLock::holder(proj), 0) << when_s << ": the lock was not released";
    }
    EXPECT_GE(killed, kills) << stage << ": most runs ended before their kill moment; the harness did not test much";
    std::cout << "[ MEASURED ] " << stage << ": " << trial << " trials (seed " << seed << ", kill moments uniform in the "
              << static_cast<int>(measured_ms) << " ms of the fastest of 3 uninterrupted runs, narrowed to " << static_cast<int>(full_ms)
              << " ms by runs that finished first; every other one in the window's last quarter): killed part way " << killed << ", finished first "
              << finished_first << ", reruns that had to redo work " << reruns_that_redid << "; reruns identical to the uninterrupted run: "
              << identical << " of " << trial << "\n";
  }

  static TempDir* dir_;
  static Reference sparse_, surface_, stereo_;
};
TempDir* CrashSafety::dir_ = nullptr;
Reference CrashSafety::sparse_, CrashSafety::surface_, CrashSafety::stereo_;

int trialsPerStage() {
  const char* e = std::getenv("PARALLAX_KILL_TRIALS");
  return e ? std::max(1, std::atoi(e)) : 20;
}

}  // namespace

TEST_F(CrashSafety, ImportKilledAtRandomMoments) { killHarness(sparse_, "import", trialsPerStage(), 101); }
TEST_F(CrashSafety, FeaturesKilledAtRandomMoments) { killHarness(sparse_, "features", trialsPerStage(), 202); }
TEST_F(CrashSafety, MatchKilledAtRandomMoments) { killHarness(sparse_, "match", trialsPerStage(), 303); }
TEST_F(CrashSafety, SfmKilledAtRandomMoments) { killHarness(sparse_, "sfm", trialsPerStage(), 404); }
TEST_F(CrashSafety, DenseKilledAtRandomMoments) { killHarness(surface(), "dense", trialsPerStage(), 505); }
TEST_F(CrashSafety, StereoRigKilledAtRandomMoments) {
  if (stereo().dir.empty()) {
    if (inCI()) FAIL() << "kitti_odometry_06_stereo missing (required in CI)";
    GTEST_SKIP() << "kitti_odometry_06_stereo not found (set PARALLAX_DATASETS)";
  }
  killHarness(stereo(), "stereo-rig", trialsPerStage(), 555);
}
TEST_F(CrashSafety, MeshKilledAtRandomMoments) { killHarness(surface(), "mesh", trialsPerStage(), 606); }
TEST_F(CrashSafety, HolesKilledAtRandomMoments) { killHarness(surface(), "holes", trialsPerStage(), 707); }
TEST_F(CrashSafety, TextureKilledAtRandomMoments) { killHarness(surface(), "texture", trialsPerStage(), 808); }
TEST_F(CrashSafety, ExportKilledAtRandomMoments) { killHarness(surface(), "export", trialsPerStage(), 909); }

TEST_F(CrashSafety, OneWriterPerProject) {
  const fs::path proj = dir_->path() / "locked";
  fs::remove_all(proj);
  fs::copy(sparse_.dir, proj, fs::copy_options::recursive);
  std::string out;
  {
    // This test process holds the project as a GUI would: a second writer is refused by pid.
    const ProjectLock lock = ProjectLock::acquire(proj);
    EXPECT_EQ(ProjectLock::holder(proj), static_cast<int>(getpid()));
    for (const std::string cmd : {" sfm " + proj.string() + " --force", " run --project " + proj.string(),
                                  " fill-hole " + proj.string() + " --undo"}) {
      EXPECT_EQ(runCommand(cliPath() + cmd, &out), 1) << cmd << "\n" << out;
      EXPECT_NE(out.find("project is in use by process " + std::to_string(getpid())), std::string::npos) << out;
    }
    // Reading is not writing: check still reports, and says who holds it.
    EXPECT_EQ(runCommand(cliPath() + " check " + proj.string(), &out), 0) << out;
    EXPECT_NE(out.find("in use by process " + std::to_string(getpid())), std::string::npos) << out;
  }
  EXPECT_EQ(ProjectLock::holder(proj), 0);
  EXPECT_EQ(runCommand(cliPath() + " sfm " + proj.string() + " -q", &out), 0) << out;

  // Two writers started at once: exactly one runs, the other is told who holds the project.
  const pid_t a = spawn(cliPath() + " sfm " + proj.string() + " --force -q");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int second = runCommand(cliPath() + " features " + proj.string() + " --force -q", &out);
  int status = 0;
  waitpid(a, &status, 0);
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(second, 1) << out;
  EXPECT_NE(out.find("project is in use by process " + std::to_string(a)), std::string::npos) << out;
}

TEST_F(CrashSafety, StaleLockIsTakenOverAndLeftoversCleanedUp) {
  const fs::path proj = dir_->path() / "stale";
  fs::remove_all(proj);
  fs::copy(sparse_.dir, proj, fs::copy_options::recursive);
  // A writer killed in the middle of everything: its lock file names it, a temp file, a staged
  // folder, and a folder swap half done (sparse moved aside, the new one not yet in place).
  const pid_t dead = spawn("sleep 30");
  kill(dead, SIGKILL);
  int status = 0;
  waitpid(dead, &status, 0);
  writeTextAtomic(proj / ".parallax.lock", std::to_string(dead) + "\n");
  writeTextAtomic(proj / ".database.db.tmp-1-abc", "half a database");
  fs::create_directories(proj / ".texture.staged");
  writeTextAtomic(proj / ".texture.staged" / "page.png", "half a page");
  fs::rename(proj / "sparse", proj / ".sparse.old");
  fs::create_directories(proj / ".sparse.tmp-77");

  std::string out;
  EXPECT_EQ(runCommand(cliPath() + " check " + proj.string(), &out), 1) << out;  // sparse/ has gone: damage
  EXPECT_NE(out.find("would put back"), std::string::npos) << out;
  EXPECT_NE(out.find("sfm          would run again"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(proj / ".database.db.tmp-1-abc")) << "check must not change the project";

  EXPECT_EQ(runCommand(cliPath() + " run --project " + proj.string() + " --until sfm", &out), 0) << out;
  EXPECT_NE(out.find("took over the lock left by process " + std::to_string(dead)), std::string::npos) << out;
  EXPECT_NE(out.find("put back " + (proj / "sparse").string()), std::string::npos) << out;
  EXPECT_NE(out.find("sfm       up to date (skipped)"), std::string::npos) << "the sparse model put back is the one project.json records\n" << out;
  EXPECT_EQ(leftovers(proj), 0u);
  EXPECT_EQ(artifactsOf(proj, "sfm"), sparse_.artifacts["sfm"]);
}

TEST_F(CrashSafety, CheckFindsDamageAndSaysWhatARerunRedoes) {
  const fs::path proj = dir_->path() / "checked";
  fs::remove_all(proj);
  fs::copy(sparse_.dir, proj, fs::copy_options::recursive);
  std::string out;
  EXPECT_EQ(runCommand(cliPath() + " check " + proj.string(), &out), 0) << out;
  EXPECT_NE(out.find("sfm          up to date"), std::string::npos) << out;
  EXPECT_NE(out.find("dense        not run yet"), std::string::npos) << out;
  EXPECT_NE(out.find("No damage found"), std::string::npos) << out;

  // One byte of the sparse model changed in place, size and time kept: only the hash tells.
  const fs::path points = proj / "sparse" / "points3D.txt";
  const auto mtime = fs::last_write_time(points);
  {
    std::fstream f(points, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-3, std::ios::end);
    f.put('7');
  }
  fs::last_write_time(points, mtime);
  EXPECT_EQ(runCommand(cliPath() + " check " + proj.string(), &out), 1) << out;
  EXPECT_NE(out.find("sfm          would run again: " + points.string() + " changed since the stage wrote it (content differs)"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("would redo: sfm, dense"), std::string::npos) << out;

  // A database cut short (a full disk, a copy that stopped): the integrity check names it.
  fs::resize_file(proj / "database.db", fs::file_size(proj / "database.db") * 6 / 10);
  EXPECT_EQ(runCommand(cliPath() + " check " + proj.string(), &out), 1) << out;
  EXPECT_NE(out.find("database     damaged"), std::string::npos) << out;
  // A rerun repairs: the database rebuilt by import (forced here, as check advises), the model redone.
  EXPECT_EQ(runCommand(cliPath() + " run --project " + proj.string() + " --until sfm --force -q", &out), 0) << out;
  EXPECT_EQ(runCommand(cliPath() + " check " + proj.string(), &out), 0) << out;
  EXPECT_EQ(artifactsOf(proj, "sfm"), sparse_.artifacts["sfm"]);
}
