#include <gtest/gtest.h>

#include <fstream>
#include <sys/stat.h>

#include "base/atomic_file.h"
#include "project/project.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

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
