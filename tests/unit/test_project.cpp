#include <gtest/gtest.h>

#include <fstream>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <mutex>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/file_digest.h"
#include "pipeline/executor.h"
#include "project/project.h"
#include "project/project_lock.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

// The times recorded in project.json are wall-clock times (nanoseconds since 1970), and a file
// rewritten with the same size is still found changed, by its content.
TEST(FileDigest, TimesSince1970AndChangesFoundByContent) {
  TempDir dir("digest");
  const fs::path f = dir / "a.txt";
  writeTextAtomic(f, "first");
  const FileDigest d = digestFile(f);
  const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_NEAR(static_cast<double>(d.mtime_ns), static_cast<double>(now_ns), 60e9);
  EXPECT_EQ(fileChangedReason(f, d, false), "");
  writeTextAtomic(f, "other");  // same size
  EXPECT_NE(fileChangedReason(f, d, true).find("content differs"), std::string::npos);
}

TEST(Project, SaveOpenRoundTrip) {
  TempDir dir("proj");
  fs::create_directories(dir / "imgs");
  Project p = Project::create(dir / "p", dir / "imgs");
  p.preset = "fast";
  ProjectImage im;
  im.name = "x.jpg";
  im.image_id = 1;
  im.width = 640;
  p.images.push_back(im);
  p.stage("features").params["max_features"] = 1234;
  p.save();
  const Project q = Project::open(dir / "p");
  EXPECT_EQ(q.preset, "fast");
  ASSERT_EQ(q.images.size(), 1u);
  EXPECT_EQ(q.images[0].width, 640);
  EXPECT_EQ(q.stages.at("features").params["max_features"].get<int>(), 1234);
  EXPECT_EQ(q.imageDir(), fs::absolute(dir / "imgs").lexically_normal());
  EXPECT_TRUE(q.executor.empty());
  EXPECT_EQ(makeExecutor(q)->name(), "local");
}

TEST(Project, ExecutorSettingsAreKeptAndChecked) {
  TempDir dir("projexec");
  fs::create_directories(dir / "imgs");
  Project p = Project::create(dir / "p", dir / "imgs");
  p.executor = {{"type", "slurm"}, {"slurm", {{"partition", "short"}, {"cpus", 4}, {"images_per_task", 1}}}};
  p.save();
  const Project q = Project::open(dir / "p");
  EXPECT_TRUE(q.unknownKeys().empty());
  EXPECT_EQ(q.executor.value("type", ""), "slurm");
  EXPECT_EQ(q.executor["slurm"].value("cpus", 0), 4);
  const auto slurm = makeExecutor(q);
  EXPECT_EQ(slurm->name(), "slurm");
  EXPECT_EQ(slurm->itemsPerTask(5000, "images"), 5u) << "at most 1000 array tasks";
  Project bad = q;
  bad.executor["slurm"]["cpus"] = 0;
  EXPECT_THROW(makeExecutor(bad), Error);
  bad.executor = {{"type", "cloud"}};
  EXPECT_THROW(makeExecutor(bad), Error);
}

TEST(ProjectLock, RecoveryLeavesThePlansWhoseTasksWentToACluster) {
  TempDir dir("recover");
  const fs::path proj = dir / "p";
  fs::create_directories(proj / "tasks" / "features");
  fs::create_directories(proj / "tasks" / "match");
  // A job on a node is writing task 1's database (its temporary name); the submitting program was
  // killed, so the plan's job record is still there.
  writeTextAtomic(proj / "tasks" / "features" / "slurm_job", "44 abc\n");
  writeTextAtomic(proj / "tasks" / "features" / ".task_1.db.tmp-2416-52eaab", "being written");
  // A local run's leftover, and one at the top.
  writeTextAtomic(proj / "tasks" / "match" / ".task_0.db.tmp-77-1", "dead");
  writeTextAtomic(proj / ".project.json.tmp-77-2", "dead");
  const auto done = recoverInterruptedWrites(proj);
  EXPECT_EQ(done.size(), 2u);
  EXPECT_TRUE(fs::exists(proj / "tasks" / "features" / ".task_1.db.tmp-2416-52eaab")) << "a cluster job's file in the making";
  EXPECT_FALSE(fs::exists(proj / "tasks" / "match" / ".task_0.db.tmp-77-1"));
  EXPECT_FALSE(fs::exists(proj / ".project.json.tmp-77-2"));
}

TEST(Project, DamagedFileGivesClearError) {
  TempDir dir("projbad");
  std::ofstream(dir / "project.json") << "{ not json";
  try {
    Project::open(dir.path());
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("project.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("damaged"), std::string::npos);
  }
}

// A hand-written project.json may leave out "stages" (none run yet) or damage it.
TEST(Project, StagesMayBeMissingButNotOfAnotherType) {
  TempDir dir("projstages");
  const std::string head = R"({"format": "parallax-project", "format_version": 1, "image_dir": "images")";
  std::ofstream(dir / "project.json") << head << "}";
  const Project p = Project::open(dir.path());
  EXPECT_TRUE(p.stages.empty());
  std::ofstream(dir / "project.json", std::ios::trunc) << head << R"(, "stages": [1, 2]})";
  try {
    Project::open(dir.path());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'stages' is not an object"), std::string::npos) << e.what();
  }
}

TEST(AtomicFile, FailedWriteLeavesOldFileAndNoTemp) {
  TempDir dir("atomic");
  const fs::path f = dir / "a.txt";
  writeTextAtomic(f, "old");
  EXPECT_THROW(writeFileAtomic(f, [](std::ostream& os) {
                 os << "half";
                 throw std::runtime_error("boom");
               }),
               std::runtime_error);
  EXPECT_EQ(readTextFile(f), "old");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) { (void)e; ++files; }
  EXPECT_EQ(files, 1);
}

TEST(AtomicFile, ReadOnlyFolderIsReportedByName) {
  if (::geteuid() == 0) {
    // root ignores permission bits; use a path under a regular file instead.
    TempDir dir("ro");
    writeTextAtomic(dir / "file", "x");
    try {
      writeTextAtomic(dir / "file" / "sub" / "a.txt", "y");
      FAIL();
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("file"), std::string::npos);
    }
    return;
  }
  TempDir dir("ro");
  ::chmod(dir.path().c_str(), 0500);
  EXPECT_THROW(writeTextAtomic(dir / "a.txt", "x"), std::exception);
  ::chmod(dir.path().c_str(), 0700);
}
