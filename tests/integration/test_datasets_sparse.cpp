// Sparse reconstruction on the real data sets, against their ground truth (issue 2's acceptance).
#include <gtest/gtest.h>

#include <iostream>

#include "eval/pose_eval.h"
#include "io/model_io.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

namespace {
struct Result {
  nlohmann::json summary;
  Reconstruction rec;
};

Result reconstruct(const fs::path& images, const std::string& tag) {
  TempDir dir(tag);
  Project p = runAll(images, dir / "p");
  Result r{p.stages.at("sfm").summary, readColmapText(dir / "p" / "sparse")};
  double total = 0;
  for (const auto& [name, s] : p.stages) total += s.seconds;
  std::cout << "[ MEASURED ] " << tag << ": registered " << r.summary["registered"] << "/" << r.summary["images"]
            << ", points " << r.summary["points"] << ", track " << r.summary["mean_track_length"] << ", reproj "
            << r.summary["mean_reprojection_error_px"] << " px, total " << total << " s\n";
  return r;
}

void report(const std::string& tag, const PoseEvaluation& ev) {
  std::cout << "[ MEASURED ] " << tag << ": rotation mean " << ev.rotation_mean_deg << " deg, max " << ev.rotation_max_deg
            << " deg, centre RMS " << ev.centre_rms << " (" << ev.centre_rms_percent << " % of extent)\n";
}
}  // namespace

TEST(DatasetSparse, MiddleburyTempleSparseRing) {
  PARALLAX_REQUIRE_DATASET(d, "middlebury_temple_sparse_ring");
  const Result r = reconstruct(d, "temple");
  EXPECT_EQ(r.summary["registered"].get<int>(), 16);
  EXPECT_EQ(r.summary["models"].get<int>(), 1);
  const PoseEvaluation ev = evaluatePoses(r.rec, readGroundTruth(d / "templeSR_par.txt", "middlebury"));
  report("temple", ev);
  EXPECT_EQ(ev.registered, 16);
  EXPECT_LE(ev.rotation_mean_deg, 0.3);
  EXPECT_LE(ev.centre_rms_percent, 0.3);
}

TEST(DatasetSparse, StrechaFountainP11) {
  PARALLAX_REQUIRE_DATASET(d, "strecha_fountain-P11");
  const Result r = reconstruct(d / "images", "fountain");
  EXPECT_EQ(r.summary["registered"].get<int>(), 11);
  const PoseEvaluation ev = evaluatePoses(r.rec, readGroundTruth(d / "gt_dense_cameras", "strecha"));
  report("fountain", ev);
  EXPECT_EQ(ev.registered, 11);
  EXPECT_LE(ev.centre_rms_percent, 1.0);
  EXPECT_LE(ev.rotation_mean_deg, 0.5);
}

TEST(DatasetSparse, StrechaHerzJesusP8) {
  PARALLAX_REQUIRE_DATASET(d, "strecha_Herz-Jesus-P8");
  const Result r = reconstruct(d / "images", "herzjesus");
  EXPECT_EQ(r.summary["registered"].get<int>(), 8);
  const PoseEvaluation ev = evaluatePoses(r.rec, readGroundTruth(d / "gt_dense_cameras", "strecha"));
  report("herzjesus", ev);
  EXPECT_EQ(ev.registered, 8);
  EXPECT_LE(ev.centre_rms_percent, 1.0);
  EXPECT_LE(ev.rotation_mean_deg, 0.5);
}

TEST(DatasetSparse, SceauxCastle) {
  PARALLAX_REQUIRE_DATASET(d, "sceaux_castle");
  const Result r = reconstruct(d, "sceaux");
  EXPECT_EQ(r.summary["registered"].get<int>(), 11);
  EXPECT_LE(r.summary["mean_reprojection_error_px"].get<double>(), 0.8);
  EXPECT_GT(r.summary["points"].get<int>(), 3000);
}

TEST(DatasetSparse, BundlerKermit) {
  PARALLAX_REQUIRE_DATASET(d, "bundler_kermit");
  const Result r = reconstruct(d, "kermit");
  EXPECT_EQ(r.summary["registered"].get<int>(), 11);
  EXPECT_LE(r.summary["mean_reprojection_error_px"].get<double>(), 0.8);
  EXPECT_GT(r.summary["points"].get<int>(), 500);
}

TEST(DatasetSparse, DisconnectedPhotoSetsGiveSeparateModels) {
  PARALLAX_REQUIRE_DATASET(kermit, "bundler_kermit");
  PARALLAX_REQUIRE_DATASET(temple, "middlebury_temple_sparse_ring");
  TempDir dir("twosets");
  fs::create_directories(dir / "imgs");
  for (const auto& d : {kermit, temple})
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".jpg" || e.path().extension() == ".png") fs::copy_file(e.path(), dir / "imgs" / e.path().filename());
  // Two unrelated objects: the photos of one share no matches with the other's.
  Project p = runAll(dir / "imgs", dir / "p", {{"import", {{"camera_mode", "per-model"}}}});
  const auto& s = p.stages.at("sfm").summary;
  EXPECT_EQ(s["models"].get<int>(), 2);
  EXPECT_EQ(s["registered"].get<int>(), 16);  // the larger model first: the temple
  ASSERT_TRUE(s.contains("other_models"));
  EXPECT_EQ(s["other_models"][0]["registered"].get<int>(), 11);
  EXPECT_TRUE(fs::exists(dir / "p" / "sparse" / "models" / "1" / "images.txt"));
  EXPECT_EQ(s["unregistered"].size(), 11u);  // kermit's photos are not in the main model
}
