// Dense reconstruction on the real data sets (issue 6's acceptance).
#include <gtest/gtest.h>

#include <iostream>

#include "base/timer.h"
#include "eval/cloud_eval.h"
#include "io/ply_cloud.h"
#include "pipeline/known_cameras_project.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

// The ring's 12 calibrated cameras, no SfM, at OpenMVS's default resolution (level 1: 640x512),
// scored against reference/reference.ply, uncropped. The reference's points lie 0.24 mm apart
// (median nearest neighbour), so tau = 0.5 mm (about 2 spacings: a correct point lies within it
// even between two reference samples) and 1 mm (OpenMVS's anchor figure, F 0.781).
TEST(DatasetDense, RobovisionRingFromKnownCameras) {
  PARALLAX_REQUIRE_DATASET(data, "robovision_ring12");
  TempDir dir("rv");
  Pipeline pipeline;
  Project p = Project::create(dir / "p", data / "images");
  const auto k = importKnownCameras(pipeline, p, data / "images", "robovision", Progress());
  EXPECT_EQ(k.matched, 12);
  Timer t;
  const auto r = pipeline.runStage(p, "dense", {{"max_image_size", 640}}, Progress());
  const double seconds = t.seconds();
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  const PointCloud ref = readCloudPly(data / "reference" / "reference.ply");
  const CloudEvaluation ev = evaluateCloud(cloud, ref, {0.0005, 0.001});
  std::cout << "[ MEASURED ] robovision_ring12 at 640 px: " << cloud.size() << " points in " << seconds
            << " s (OpenMVS 124 s), reference spacing " << ev.reference_spacing << "; F at 0.5 mm " << ev.scores[0].fscore
            << " (" << ev.scores[0].precision << " / " << ev.scores[0].completeness << "), F at 1 mm " << ev.scores[1].fscore
            << " (" << ev.scores[1].precision << " / " << ev.scores[1].completeness << "), OpenMVS 0.750 / 0.781\n";
  EXPECT_EQ(r.summary["depth_maps"].get<int>(), 12);
  EXPECT_GT(ev.scores[1].fscore, 0.80);  // OpenMVS: 0.781
  EXPECT_GT(ev.scores[0].fscore, 0.75);  // OpenMVS: 0.750
  EXPECT_GT(ev.scores[1].precision, 0.8);
  EXPECT_GT(ev.scores[1].completeness, 0.8);
}

namespace {
void strechaDense(const std::string& name, size_t min_points) {
  PARALLAX_REQUIRE_DATASET(data, name);
  TempDir dir(name);
  Timer t;
  Project p = runAll(data / "images", dir / "p", {}, "balanced", "dense");
  const auto& s = p.stages.at("dense").summary;
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  std::cout << "[ MEASURED ] " << name << " balanced: " << cloud.size() << " points, dense " << p.stages.at("dense").seconds
            << " s, whole pipeline " << t.seconds() << " s, peak memory " << s["peak_memory_mb"] << " MB\n";
  EXPECT_EQ(s["depth_maps"].get<int>(), s["views"].get<int>());
  EXPECT_GT(cloud.size(), min_points);
  // Colours come from the photos (the fountain's stone is not grey 128).
  double mean = 0;
  for (const auto& c : cloud.rgb) mean += (c[0] + c[1] + c[2]) / 3.0;
  mean /= cloud.size();
  EXPECT_GT(mean, 40);
  EXPECT_LT(mean, 220);
}
}  // namespace

TEST(DatasetDense, StrechaFountainFromOwnSparseModel) { strechaDense("strecha_fountain-P11", 1000000); }
TEST(DatasetDense, StrechaHerzJesusFromOwnSparseModel) { strechaDense("strecha_Herz-Jesus-P8", 1000000); }
