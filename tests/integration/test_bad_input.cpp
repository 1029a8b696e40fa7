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

// A calibration file of the user's own (import-cameras --format intrinsics --intrinsics-only): a
// photo it names that is not there, and values no lens has, are refused naming the file, the photo
// and the value; the project gets no known intrinsics.
TEST(BadInput, IntrinsicsFileWithMissingPhotosOrImpossibleValuesIsRefused) {
  TempDir dir("intrinsics");
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " sample " + (dir / "s").string() + " --views 4 --width 160 --height 120 -q", &out), 0) << out;
  auto write = [&](const std::string& name, const std::string& extra_name, const std::string& params) {
    nlohmann::json j;
    for (int v = 0; v < 4; ++v) {
      char n[32];
      std::snprintf(n, sizeof n, "view_%03d.png", v);
      j[n] = {{"model", "RADIAL"}, {"width", 160}, {"height", 120}, {"params", nlohmann::json::parse(v == 2 ? params : "[155, 79.5, 59.5, 0, 0]")}};
    }
    if (!extra_name.empty()) j[extra_name] = j["view_000.png"];
    std::ofstream(dir / name) << j.dump();
    return (dir / name).string();
  };
  const std::string cmd = cliPath() + " import-cameras " + (dir / "p").string() + " --images " + (dir / "s" / "images").string() +
                          " --format intrinsics --intrinsics-only ";
  const std::string good = write("good.json", "", "[155, 79.5, 59.5, 0, 0]");
  EXPECT_EQ(runCommand(cmd + write("extra.json", "view_999.png", "[155, 79.5, 59.5, 0, 0]"), &out), 1);
  EXPECT_NE(out.find("extra.json: names 1 photo(s) not in"), std::string::npos) << out;
  EXPECT_NE(out.find("view_999.png"), std::string::npos) << out;
  EXPECT_EQ(runCommand(cmd + write("focal.json", "", "[-3, 79.5, 59.5, 0, 0]"), &out), 1);
  EXPECT_NE(out.find("focal.json: view_002.png: focal length -3"), std::string::npos) << out;
  EXPECT_EQ(runCommand(cmd + write("centre.json", "", "[155, 400, 59.5, 0, 0]"), &out), 1);
  EXPECT_NE(out.find("view_002.png: principal point (400"), std::string::npos) << out;
  EXPECT_EQ(runCommand(cmd + write("k.json", "", "[155, 79.5, 59.5, 7, 0]"), &out), 1);
  EXPECT_NE(out.find("view_002.png: distortion coefficient 7"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "p" / "known_intrinsics.json"));
  // Without --intrinsics-only there are no poses to take.
  EXPECT_EQ(runCommand(cliPath() + " import-cameras " + (dir / "q").string() + " --images " + (dir / "s" / "images").string() +
                           " --format intrinsics " + good, &out), 1);
  EXPECT_NE(out.find("import it with --intrinsics-only"), std::string::npos) << out;
  // The good file: taken, and sfm keeps it.
  EXPECT_EQ(runCommand(cmd + good, &out), 0) << out;
  EXPECT_NE(out.find("known intrinsics for 4 photos"), std::string::npos) << out;
  EXPECT_TRUE(Project::open(dir / "p").stages.at("sfm").params["keep_intrinsics"].get<bool>());
}

// A numbered sequence with frames missing, matched sequentially: the gap is named (log and summary)
// and the frames either side are still compared.
TEST(BadInput, SequenceWithAGapIsNamedAndBridged) {
  TempDir dir("gap");
  std::string out;
  ASSERT_EQ(runCommand(cliPath() + " sample " + (dir / "s").string() + " --views 16 --width 320 --height 240 -q", &out), 0) << out;
  for (int v : {6, 7, 8}) {
    char n[32];
    std::snprintf(n, sizeof n, "view_%03d.png", v);
    fs::remove(dir / "s" / "images" / n);
  }
  EXPECT_EQ(runCommand(cliPath() + " run --project " + (dir / "p").string() + " --images " + (dir / "s" / "images").string() +
                           " --until match --match.mode sequential --match.overlap 3",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("the sequence has a gap: view_006.png .. view_008.png missing (3 frames), between view_005.png and view_009.png"),
            std::string::npos)
      << out;
  const Project p = Project::open(dir / "p");
  const auto& m = p.stages.at("match").summary;
  ASSERT_EQ(m["sequence_gaps"].size(), 1u);
  EXPECT_EQ(m["pairs"].get<int>(), 13 * 3 - 6);  // 13 photos, 3 following each, fewer at the end
  EXPECT_TRUE(m["isolated_images"].empty()) << m.dump();  // every photo still has a verified partner
}
