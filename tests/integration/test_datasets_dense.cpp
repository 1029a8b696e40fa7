// Dense reconstruction on the real data sets (issue 6's acceptance).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <set>

#include "base/timer.h"
#include "eval/cloud_eval.h"
#include "io/ply_cloud.h"
#include "io/ply_mesh.h"
#include "mvs/patch_file.h"
#include "pipeline/hole_edits.h"
#include "pipeline/known_cameras_project.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

// The ring's 12 calibrated cameras, no SfM, at OpenMVS's default resolution (level 1: 640x512),
// scored against reference/reference.ply, uncropped. The reference's points lie 0.24 mm apart
// (median nearest neighbour), so tau = 0.5 mm (about 2 spacings: a correct point lies within it
// even between two reference samples) and 1 mm (OpenMVS's anchor figure, F 0.781).
namespace {
void robovisionDense(const std::string& method) {
  PARALLAX_REQUIRE_DATASET(data, "robovision_ring12");
  TempDir dir("rv");
  Pipeline pipeline;
  Project p = Project::create(dir / "p", data / "images");
  const auto k = importKnownCameras(pipeline, p, data / "images", "robovision", Progress());
  EXPECT_EQ(k.matched, 12);
  Timer t;
  const auto r = pipeline.runStage(p, "dense", {{"max_image_size", 640}, {"method", method}}, Progress());
  const double seconds = t.seconds();
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  const PointCloud ref = readCloudPly(data / "reference" / "reference.ply");
  const CloudEvaluation ev = evaluateCloud(cloud, ref, {0.0005, 0.001});
  std::cout << "[ MEASURED ] robovision_ring12 at 640 px, " << method << ": " << cloud.size() << " points in " << seconds
            << " s (OpenMVS 124 s), peak memory " << r.summary["peak_memory_mb"] << " MB, reference spacing " << ev.reference_spacing
            << "; F at 0.5 mm " << ev.scores[0].fscore << " (" << ev.scores[0].precision << " / " << ev.scores[0].completeness
            << "), F at 1 mm " << ev.scores[1].fscore << " (" << ev.scores[1].precision << " / " << ev.scores[1].completeness
            << "), OpenMVS 0.750 / 0.781\n";
  EXPECT_EQ(r.summary["depth_maps"].get<int>(), 12);
  EXPECT_EQ(r.summary["method"], method);
  EXPECT_GT(ev.scores[1].fscore, 0.80) << method;  // OpenMVS: 0.781
  EXPECT_GT(ev.scores[0].fscore, 0.75) << method;  // OpenMVS: 0.750
  EXPECT_GT(ev.scores[1].precision, 0.8) << method;
  EXPECT_GT(ev.scores[1].completeness, 0.8) << method;
}
}  // namespace

TEST(DatasetDense, RobovisionRingFromKnownCameras) { robovisionDense("patchmatch"); }

// Issue 33: the ring's photos as a dim room or a high ISO takes them (grey levels x 0.25 and x 0.1,
// rounded to 8 bits as a camera writes them; Gaussian noise of 4 grey levels), against the photos
// as they are, all from the given cameras at 640 px by PatchMatch. Noise: F at 1 mm within 0.05
// (measured 0.889 vs 0.906). Darkened, the texture below a few original grey levels is rounded
// away at full size: measured 0.25: 66 % of the points, F 0.869; 0.1: 22 %, F 0.672; the bounds
// below keep those from falling back (before: 0.25 gave 15 % and F 0.61).
namespace {
struct SpoiledRun {
  size_t points = 0;
  double fscore = 0;
  nlohmann::json pixels;
  size_t resolved = 0;  // points whose colour, undone of the darkening, is at least 24 grey levels
};
SpoiledRun robovisionSpoiled(const fs::path& data, const fs::path& dir, double gain, double noise) {
  spoilPhotos(data / "images", dir / "images", gain, noise);
  Pipeline pipeline;
  Project p = Project::create(dir / "p", dir / "images");
  importKnownCameras(pipeline, p, dir / "images", "robovision", Progress());
  const auto r = pipeline.runStage(p, "dense", {{"max_image_size", 640}}, Progress());
  const PointCloud cloud = readCloudPly(p.denseDir() / "fused.ply");
  const CloudEvaluation ev = evaluateCloud(cloud, readCloudPly(data / "reference" / "reference.ply"), {0.001});
  std::cout << "[ MEASURED ] robovision_ring12 x " << gain << ", noise " << noise << ": " << cloud.size() << " points, F at 1 mm "
            << ev.scores[0].fscore << "; pixels " << r.summary["pixels"]["total"].dump() << "\n";
  size_t resolved = 0;
  for (const auto& c : cloud.rgb) resolved += (c[0] + c[1] + c[2]) / 3.0 / gain >= 24.0;
  return {cloud.size(), ev.scores[0].fscore, r.summary["pixels"], resolved};
}
}  // namespace

TEST(DatasetDense, RobovisionDarkAndNoisyPhotos) {
  PARALLAX_REQUIRE_DATASET(data, "robovision_ring12");
  TempDir dir("rv_dark");
  const SpoiledRun normal = robovisionSpoiled(data, dir / "normal", 1.0, 0.0);
  const SpoiledRun dark = robovisionSpoiled(data, dir / "dark", 0.25, 0.0);
  const SpoiledRun darker = robovisionSpoiled(data, dir / "darker", 0.1, 0.0);
  const SpoiledRun grainy = robovisionSpoiled(data, dir / "grainy", 1.0, 4.0);
  EXPECT_GT(normal.fscore, 0.88);
  EXPECT_GT(dark.points, 0.6 * normal.points);
  EXPECT_GT(dark.fscore, normal.fscore - 0.06);
  EXPECT_GT(darker.points, 0.15 * normal.points);
  EXPECT_GT(darker.fscore, 0.6);
  EXPECT_GT(grainy.fscore, normal.fscore - 0.05);
  // Where the darkened photos still resolve the surface (at least 24 original grey levels, 6 after
  // x 0.25), they give as many points as the photos as they are: what is lost is the walnut's
  // darker skin, whose texture the rounding to 8 bits took (measured: original grey 8-16: 0.47 of
  // the points; 16-24: 0.79; 24 and above: 1.04).
  std::cout << "[ MEASURED ] robovision_ring12 points on surfaces of 24 grey levels or more: " << normal.resolved << " as they are, "
            << dark.resolved << " at x 0.25\n";
  EXPECT_GE(dark.resolved, 0.95 * normal.resolved);
  // Where the points went, in the summary a user reads: per view, and more of the darker photos
  // too dark to match.
  ASSERT_EQ(darker.pixels["views"].size(), 12u);
  EXPECT_GT(darker.pixels["total"]["dark"].get<double>(), 2.0 * normal.pixels["total"]["dark"].get<double>());
  EXPECT_GT(normal.pixels["total"]["matched"].get<double>(), 40.0);
}
TEST(DatasetDense, RobovisionRingFromKnownCamerasByPmvs) { robovisionDense("pmvs"); }

// Issue 10's view clustering: the fountain's 11 given cameras split into clusters of at most 6
// views, each densified on its own and merged, against one PMVS run over all 11 (at 640 px, to keep
// CI short). tau is twice the single run's point spacing: two samplings of the same surface lie
// up to about one spacing apart.
TEST(DatasetDense, StrechaFountainPmvsClustersAgreeWithOneRun) {
  PARALLAX_REQUIRE_DATASET(data, "strecha_fountain-P11");
  TempDir dir("fountain-pmvs");
  Pipeline pipeline;
  const nlohmann::json params = {{"max_image_size", 640}, {"method", "pmvs"}};
  Project whole = Project::create(dir / "whole", data / "images");
  importKnownCameras(pipeline, whole, data / "gt_dense_cameras", "strecha", Progress());
  Timer t;
  pipeline.runStage(whole, "dense", params, Progress());
  const double whole_s = t.seconds();
  Project split = Project::create(dir / "split", data / "images");
  importKnownCameras(pipeline, split, data / "gt_dense_cameras", "strecha", Progress());
  nlohmann::json split_params = params;
  split_params["max_cluster_views"] = 6;
  t = Timer();
  const auto r = pipeline.runStage(split, "dense", split_params, Progress());
  const double split_s = t.seconds();
  const PointCloud one = readCloudPly(whole.denseDir() / "fused.ply");
  const PointCloud merged = readCloudPly(split.denseDir() / "fused.ply");
  const double spacing = evaluateCloud(one, one, {1.0}).reference_spacing;
  const CloudEvaluation ev = evaluateCloud(merged, one, {2 * spacing});
  const int clusters = r.summary["pmvs"]["clusters"].get<int>();
  std::cout << "[ MEASURED ] fountain-P11 PMVS at 640 px: one run " << one.size() << " points in " << whole_s << " s; " << clusters
            << " clusters of at most 6 views " << merged.size() << " points (" << r.summary["pmvs"]["patches_before_merge"]
            << " before merging) in " << split_s << " s; against the one run at tau " << 2 * spacing << ": precision "
            << ev.scores[0].precision << ", completeness " << ev.scores[0].completeness << ", F " << ev.scores[0].fscore << "\n";
  EXPECT_GE(clusters, 2);
  for (size_t k = 0; k < static_cast<size_t>(clusters); ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "cluster_%03zu.patch", k);
    const auto patches = readPatchFile(split.denseDir() / "clusters" / name);
    std::set<int> views;
    for (const Patch& q : patches) views.insert(q.good.begin(), q.good.end());
    EXPECT_LE(views.size(), 6u) << name;
  }
  EXPECT_GE(ev.scores[0].fscore, 0.9);
  EXPECT_LT(merged.size(), 1.5 * one.size());  // duplicates of the clusters' overlap are merged
}

namespace {
void strechaDense(const std::string& name, size_t min_points, bool surface = false) {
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
  if (!surface) return;
  // On to the textured model (OpenMVS: ReconstructMesh 147 s, TextureMesh 408 s on this set).
  Pipeline pipeline;
  Timer ts;
  const auto m = pipeline.runStage(p, "mesh", {}, Progress());
  const double mesh_s = ts.seconds();
  const auto h = pipeline.runStage(p, "holes", {}, Progress());
  Timer tt;
  const auto tx = pipeline.runStage(p, "texture", {}, Progress());
  const double texture_s = tt.seconds();
  pipeline.runStage(p, "export", {}, Progress());
  double coverage = 0;
  const double mad = texturedPhotoDifference(p, 0, &coverage);
  std::cout << "[ MEASURED ] " << name << " surface: mesh " << m.summary["faces"] << " faces in " << mesh_s << " s, holes "
            << h.summary["holes"] << " (" << h.summary["filled"] << " filled), texture " << tx.summary["charts"] << " charts in "
            << texture_s << " s (OpenMVS 408 s), textured model vs photo 0: " << mad << " over " << coverage * 100 << " %\n";
  EXPECT_GT(m.summary["faces"].get<size_t>(), 500000u);
  EXPECT_LT(mad, 15.0);
  EXPECT_GT(coverage, 0.4);
  EXPECT_TRUE(std::filesystem::exists(p.exportDir() / "model.obj"));
}
}  // namespace

// Photos to a textured model on the fountain (about 5 minutes on a fast 2-core machine, 10 on a slow
// one) and another 3 minutes of the same path on Herz-Jesus: run by tests/bench/dense_long.sh, not
// CI, which meets the same stages on real data in DatasetSurface.RobovisionRingEndToEnd and the
// fountain's dense stage in StrechaFountainPmvsClustersAgreeWithOneRun.
TEST(DatasetDenseLong, StrechaFountainFromOwnSparseModelToTexturedModel) { strechaDense("strecha_fountain-P11", 1000000, true); }
TEST(DatasetDenseLong, StrechaHerzJesusFromOwnSparseModel) { strechaDense("strecha_Herz-Jesus-P8", 1000000); }

// Issue 7's acceptance on real data: the robovision ring from its given cameras through dense, mesh,
// holes, texture and export; the mesh against the reference cloud, the textured model against the
// photos. And the reference cloud itself meshed (it carries normals).
TEST(DatasetSurface, RobovisionRingEndToEnd) {
  PARALLAX_REQUIRE_DATASET(data, "robovision_ring12");
  TempDir dir("rvs");
  Pipeline pipeline;
  Project p = Project::create(dir / "p", data / "images");
  importKnownCameras(pipeline, p, data / "images", "robovision", Progress());
  pipeline.runStage(p, "dense", {{"max_image_size", 640}}, Progress());
  Timer t;
  const auto m = pipeline.runStage(p, "mesh", {{"depth", 9}}, Progress());
  const auto h = pipeline.runStage(p, "holes", {}, Progress());
  const auto tx = pipeline.runStage(p, "texture", {}, Progress());
  pipeline.runStage(p, "export", {}, Progress());
  const TriangleMesh mesh = readMeshPly(p.textureDir() / "model.ply");
  const PointCloud ref = readCloudPly(data / "reference" / "reference.ply");
  // Mesh vertices near the walnut (within 2 mm of the reference: the plate and mount are meshed too)
  // against the reference surface.
  PointCloud verts;
  verts.xyz = mesh.vertices;
  std::vector<double> d = nearestDistances(verts, ref);
  std::vector<double> near;
  for (double x : d)
    if (x < 0.002) near.push_back(x);
  std::sort(near.begin(), near.end());
  ASSERT_GT(near.size(), 10000u);
  const double median = near[near.size() / 2], p90 = near[near.size() * 9 / 10];
  double coverage = 0;
  const double mad = texturedPhotoDifference(p, 0, &coverage);
  std::cout << "[ MEASURED ] robovision surface: mesh " << m.summary["faces"] << " faces, holes " << h.summary["holes"] << " found "
            << h.summary["filled"] << " filled, texture " << tx.summary["charts"] << " charts; mesh/holes/texture/export "
            << t.seconds() << " s; vertices on the walnut: median " << median * 1000 << " mm, p90 " << p90 * 1000
            << " mm from the reference; textured model vs photo 0: " << mad << " over " << coverage * 100 << " %\n";
  EXPECT_LT(median, 0.0003);
  EXPECT_LT(p90, 0.001);
  EXPECT_LT(mad, 12.0);
  EXPECT_GT(coverage, 0.08);  // the walnut fills about a tenth of each (dark) frame
  EXPECT_TRUE(std::filesystem::exists(p.exportDir() / "model.glb"));
  // The reference cloud alone (normals given), meshed and its holes filled.
  const auto rs = meshCloudFile(data / "reference" / "reference.ply", pipeline.find("mesh")->schema().resolve(Preset::Balanced, {{"depth", 9}}),
                                dir / "reference_mesh.ply", Progress());
  const TriangleMesh rm = readMeshPly(dir / "reference_mesh.ply");
  PointCloud rv;
  rv.xyz = rm.vertices;
  std::vector<double> rd = nearestDistances(rv, ref);
  std::sort(rd.begin(), rd.end());
  std::cout << "[ MEASURED ] robovision reference cloud meshed: " << rs["faces"] << " faces, " << rs["holes"]
            << " holes; vertex distance to the cloud median " << rd[rd.size() / 2] * 1000 << " mm\n";
  EXPECT_LT(rd[rd.size() / 2], 0.0002);
  const auto filled = processHoles(rm, {}, pipeline.find("holes")->schema().resolve(Preset::Balanced, {}), dir / "ref_holes", Progress());
  EXPECT_LE(filled["open_after"].get<size_t>(), filled["holes"].get<size_t>());
  EXPECT_EQ(filled["holes"].get<size_t>(), rs["holes"].get<size_t>());
}
