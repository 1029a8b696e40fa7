// Sparse reconstruction at scale: the synthetic sample from 300 views (three rings, 320 x 240),
// matched by image retrieval (what `match.mode = auto` picks above 40 photos), every view
// registered, the cameras against the renderer's own.
#include <gtest/gtest.h>

#include "eval/pose_eval.h"
#include "eval/synthetic_scene.h"
#include "io/model_io.h"
#include "matching/pair_selection.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

TEST(SparseScale, ThreeHundredViewsByRetrievalAllRegistered) {
  TempDir dir("scale");
  SampleOptions opt;
  opt.views = 300;
  opt.width = 320;
  opt.height = 240;
  opt.focal = 310;
  opt.supersample = 1;
  writeSyntheticSample(dir.path() / "scene", opt, Progress());
  const fs::path proj = dir.path() / "project";
  Project p = runAll(dir.path() / "scene" / "images", proj);
  const auto& m = p.stages.at("match").summary;
  EXPECT_EQ(m["mode"].get<std::string>(), "retrieval");
  // Every pair would be 44,850; retrieval asks for about 20 + 3 per photo.
  const int pairs = m["pairs"].get<int>();
  EXPECT_LT(pairs, 300 * 23);
  EXPECT_GT(m["verified_pairs"].get<int>(), pairs * 8 / 10) << "retrieved pairs that do not overlap";
  const auto& s = p.stages.at("sfm").summary;
  EXPECT_EQ(s["registered"].get<int>(), 300);
  EXPECT_EQ(s["models"].get<int>(), 1);
  const Reconstruction rec = readColmapText(proj / "sparse");
  const PoseEvaluation ev = evaluatePoses(rec, readGroundTruth(dir.path() / "scene" / "gt", "colmap"));
  EXPECT_EQ(ev.registered, 300);
  EXPECT_LT(ev.rotation_mean_deg, 0.15);
  EXPECT_LT(ev.rotation_max_deg, 0.5);
  EXPECT_LT(ev.centre_rms_percent, 0.2);
  EXPECT_NEAR(rec.cameras.begin()->second.focalX(), 310.0, 3.0);
  std::cout << "[ MEASURED ] 300 views: " << pairs << " pairs (" << m["verified_pairs"].get<int>() << " verified), match "
            << p.stages.at("match").seconds << " s, sfm " << p.stages.at("sfm").seconds << " s; rotation mean " << ev.rotation_mean_deg
            << " deg, max " << ev.rotation_max_deg << ", centre RMS " << ev.centre_rms_percent << " % of the extent\n";
}
