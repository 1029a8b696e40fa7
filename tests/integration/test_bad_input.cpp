// Bad input: clear messages naming the file and the problem, skipping what can be skipped,
// a non-zero exit where nothing can be made, and nothing half-written.
#include <gtest/gtest.h>

#include <fstream>

#include "base/error.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {
void copyFirstN(const fs::path& from, const fs::path& to, int n, const std::string& ext) {
  fs::create_directories(to);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(from))
    if (e.path().extension() == ext) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (int i = 0; i < n && i < static_cast<int>(files.size()); ++i) fs::copy_file(files[i], to / files[i].filename());
}
}  // namespace

TEST(BadInput, BrokenFilesAreSkippedByNameAndTheRunGoesOn) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  TempDir dir("bad");
  const fs::path imgs = dir / "imgs";
  copyFirstN(kermit, imgs, 11, ".jpg");
  std::ofstream(imgs / "zero.jpg").close();                       // zero bytes
  std::ofstream(imgs / "notes.png") << "this is not a picture";   // not an image
  {                                                               // truncated JPEG
    std::ifstream in(kermit / "kermit000.jpg", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(imgs / "truncated.jpg", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  std::ofstream(imgs / "readme.txt") << "ignored: not an image extension";
  std::string out;
  // To the sparse model: what the broken files could break (the dense stages read the same list).
  const int rc = runCommand(cliPath() + " run --images " + imgs.string() + " --project " + (dir / "p").string() + " --until sfm", &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("zero.jpg: file is empty"), std::string::npos) << out;
  EXPECT_NE(out.find("notes.png: not a readable image"), std::string::npos) << out;
  EXPECT_NE(out.find("truncated.jpg: JPEG is truncated"), std::string::npos) << out;
  const Project p = Project::open(dir / "p");
  EXPECT_EQ(p.usableImages(), 11);
  EXPECT_EQ(p.stages.at("sfm").summary["registered"].get<int>(), 11);
}

TEST(BadInput, TooFewImagesFailsWithReason) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  TempDir dir("few");
  copyFirstN(kermit, dir / "one", 1, ".jpg");
  std::string out;
  EXPECT_EQ(runCommand(cliPath() + " run --images " + (dir / "one").string() + " --project " + (dir / "p").string(), &out), 1);
  EXPECT_NE(out.find("1 usable image"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "p" / "database.db"));
  fs::create_directories(dir / "empty");
  EXPECT_EQ(runCommand(cliPath() + " run --images " + (dir / "empty").string() + " --project " + (dir / "q").string(), &out), 1);
  EXPECT_NE(out.find("contains no JPEG, PNG or TIFF"), std::string::npos) << out;
}

TEST(BadInput, ImagesThatShareNothingGiveNoModelAndNoSparseFolder) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  PARALLAX_REQUIRE_DATASET(temple, "middlebury_temple_sparse_ring");
  TempDir dir("unrelated");
  copyFirstN(kermit, dir / "imgs", 1, ".jpg");
  copyFirstN(temple, dir / "imgs", 1, ".png");
  std::string out;
  EXPECT_EQ(runCommand(cliPath() + " run --images " + (dir / "imgs").string() + " --project " + (dir / "p").string(), &out), 1);
  EXPECT_NE(out.find("no model could be built"), std::string::npos) << out;
  EXPECT_NE(out.find("shares no verified matches"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "p" / "sparse"));
}

TEST(BadInput, UnwritableProjectFolderIsNamed) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  TempDir dir("ro");
  std::ofstream(dir / "blocker") << "a file where the project folder should go";
  std::string out;
  const fs::path proj = dir / "blocker" / "project";
  EXPECT_EQ(runCommand(cliPath() + " run --images " + kermit.string() + " --project " + proj.string(), &out), 1);
  EXPECT_NE(out.find("blocker"), std::string::npos) << out;
  EXPECT_NE(out.find("error:"), std::string::npos) << out;
}
