#include <gtest/gtest.h>

#include "base/error.h"
#include "base/progress.h"
#include "features/feature_extractor.h"
#include "eval/synthetic_scene.h"
#include "matching/descriptor_matcher.h"
#include "matching/image_retrieval.h"
#include "matching/two_view_verifier.h"
#include "mesh/holes.h"
#include "mesh/mesh_cleanup.h"
#include "mesh/poisson.h"
#include "mvs/dense_reconstructor.h"
#include "mvs/fusion.h"
#include "mvs/patch_match.h"
#include "mvs/view_clusters.h"
#include "mvs/view_selection.h"
#include "sfm/bundle_adjustment.h"
#include "sfm/incremental_mapper.h"
#include "stereo/stereo_fusion.h"
#include "texture/texturing.h"

using namespace parallax;

namespace {
// The message of the Error that f throws, or "" when it throws none.
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(OptionChecks, EveryDefaultPasses) {
  EXPECT_NO_THROW(PatchMatchOptions().check());
  EXPECT_NO_THROW(FusionOptions().check());
  EXPECT_NO_THROW(PmvsOptions().check());
  DenseOptions dense;
  EXPECT_NO_THROW(dense.check());
  dense.method = DenseMethod::Pmvs;
  EXPECT_NO_THROW(dense.check());
  EXPECT_NO_THROW(TextureOptions().check());
  EXPECT_NO_THROW(FeatureOptions().check());
  EXPECT_NO_THROW(PoissonOptions().check());
  EXPECT_NO_THROW(BundleOptions().check());
  EXPECT_NO_THROW(MatchOptions().check());
  EXPECT_NO_THROW(VerifyOptions().check());
  EXPECT_NO_THROW(RetrievalOptions().check());
  EXPECT_NO_THROW(CleanupOptions().check());
  EXPECT_NO_THROW(FillOptions().check());
  EXPECT_NO_THROW(ViewClusterOptions().check());
  EXPECT_NO_THROW(ViewSelectionOptions().check());
  EXPECT_NO_THROW(MapperOptions().check());
  EXPECT_NO_THROW(StereoFusionOptions().check());
  EXPECT_NO_THROW(SampleOptions().check());
}

// A direct caller of the algorithms gets the refusal the CLI would give, naming the parameter.
TEST(OptionChecks, DirectCallersAreRefusedWithTheParameterNamed) {
  PatchMatchOptions pm;
  pm.window_radius = 0;
  EXPECT_EQ(errorOf([&] { runPatchMatch(PatchMatchProblem(), pm, Progress()); }), "dense.window_radius: must be between 1 and 32 (is 0)");
  pm = PatchMatchOptions();
  pm.geometric_neighbours = 6;
  EXPECT_EQ(errorOf([&] { pm.check(); }), "dense.geometric_neighbours: must be 4 or 8 (is 6)");
  FusionOptions fusion;
  fusion.max_normal_deg = -1;
  EXPECT_EQ(errorOf([&] { fuseDepthMaps({}, fusion, Progress()); }), "dense.max_normal_deg: must be between 1e-06 and 180 (is -1)");
  DenseOptions dense;
  dense.method = DenseMethod::Pmvs;
  dense.pmvs.window = 8;
  EXPECT_EQ(errorOf([&] { dense.check(); }), "dense.pmvs_window: must be odd (is 8)");
  TextureOptions texture;
  texture.page_size = 10;
  TriangleMesh mesh;
  TextureReport report;
  EXPECT_EQ(errorOf([&] { layoutTexture(mesh, {}, {}, texture, {}, Progress(), report); }),
            "texture.max_page_size: must be at least 64 (is 10)");
  FeatureOptions features;
  features.contrast_threshold = 0;
  EXPECT_EQ(errorOf([&] { extractFeatures(cv::Mat(32, 32, CV_8UC1, cv::Scalar(0)), features); }),
            "features.contrast_threshold: must be above 0 (is 0)");
  PoissonOptions poisson;
  poisson.depth = 40;
  EXPECT_EQ(errorOf([&] { poisson.check(); }), "mesh.depth: must be between 1 and 16 (is 40)");
}

TEST(OptionChecks, SparseAndStereoOptionsAreRefusedWithTheParameterNamed) {
  MatchOptions match;
  match.ratio = 1.5;
  EXPECT_EQ(errorOf([&] { match.check(); }), "match.ratio: must be between 1e-06 and 1 (is 1.5)");
  MapperOptions mapper;
  mapper.refine_distortion = "k3";
  EXPECT_EQ(errorOf([&] { IncrementalMapper(MapperInput(), mapper); }), "sfm.refine_distortion 'k3': is none of auto, none, k1, k1k2");
  ViewSelectionOptions views;
  views.min_angle_deg = 20;  // above good_angle_deg
  EXPECT_EQ(errorOf([&] { views.check(); }), "dense.min_angle_deg: must be between 0 and 10 (is 20)");
  StereoFusionOptions stereo;
  stereo.neighbourhood = 2;
  EXPECT_EQ(errorOf([&] { stereo.check(); }), "stereo-rig.neighbourhood: must be odd (1, 3, 5, ...) (is 2)");
  stereo = StereoFusionOptions();
  stereo.disparity.max_disparity = 100;
  EXPECT_EQ(errorOf([&] { stereo.check(); }), "stereo-rig.max_disparity: must be a positive multiple of 16 (is 100)");
}
