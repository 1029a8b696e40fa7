// Dense building blocks: COLMAP arrays, PLY clouds, cloud evaluation, filters, known cameras,
// view selection, and PatchMatch + fusion on a small rendered scene with known depth.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "base/atomic_file.h"
#include "base/error.h"
#include "eval/cloud_eval.h"
#include "io/known_cameras.h"
#include "io/ply_cloud.h"
#include "mvs/depth_map.h"
#include "base/thread_pool.h"
#include "mvs/fusion.h"
#include "mvs/matching_image.h"
#include "mvs/patch_match.h"
#include "mvs/patch_file.h"
#include "mvs/pmvs.h"
#include "mvs/view_clusters.h"
#include "mvs/view_selection.h"
#include "support/test_support.h"

using namespace parallax;
using namespace parallax::test;

TEST(ColmapArray, WritesChannelMajorWithTextHeaderAndReadsBack) {
  TempDir dir("array");
  NormalMap n;
  n.width = 3;
  n.height = 2;
  for (int i = 0; i < 6; ++i)
    for (int c = 0; c < 3; ++c) n.normal.push_back(10.0f * c + i);  // channel c, pixel i
  writeNormalMap(dir / "n.bin", n);
  const std::string bytes = readTextFile(dir / "n.bin");
  ASSERT_EQ(bytes.substr(0, 6), "3&2&3&");
  ASSERT_EQ(bytes.size(), 6u + 18u * 4u);
  float first[7];
  std::memcpy(first, bytes.data() + 6, sizeof(first));
  // Channel 0 of all six pixels first (0..5), then channel 1 starts at 10.
  for (int i = 0; i < 6; ++i) EXPECT_EQ(first[i], float(i));
  EXPECT_EQ(first[6], 10.0f);
  const NormalMap back = readNormalMap(dir / "n.bin");
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.normal, n.normal);
  EXPECT_THROW(readDepthMap(dir / "n.bin"), Error);  // three channels is not a depth map
  // A truncated file and a garbage header are refused with the file's name.
  writeTextAtomic(dir / "short.bin", "4&4&1&abc");
  try {
    readDepthMap(dir / "short.bin");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.bin"), std::string::npos);
  }
  writeTextAtomic(dir / "bad.bin", "x&4&1&");
  EXPECT_THROW(readDepthMap(dir / "bad.bin"), Error);
}

TEST(PlyCloud, BinaryRoundTripAndAsciiWithExtraProperties) {
  TempDir dir("ply");
  PointCloud c;
  for (int i = 0; i < 100; ++i) {
    c.xyz.emplace_back(i * 0.5f, -i * 0.25f, 1.0f + i);
    c.normal.emplace_back(0.0f, 0.0f, 1.0f);
    c.rgb.push_back({uint8_t(i), uint8_t(2 * i), 7});
  }
  writeCloudPly(c, dir / "c.ply");
  const PointCloud r = readCloudPly(dir / "c.ply");
  ASSERT_EQ(r.size(), 100u);
  EXPECT_EQ(r.xyz[42], c.xyz[42]);
  EXPECT_EQ(r.normal[42], c.normal[42]);
  EXPECT_EQ(r.rgb[42], c.rgb[42]);
  // The robovision reference's layout: ASCII, normals, colours with alpha, an empty face element.
  writeTextAtomic(dir / "a.ply",
                  "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                  "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty uchar green\n"
                  "property uchar blue\nproperty uchar alpha\nelement face 0\nproperty list uchar int vertex_indices\n"
                  "end_header\n1 2 3 0 0 1 9 8 7 255\n4 5 6 0 1 0 1 2 3 255\n");
  const PointCloud a = readCloudPly(dir / "a.ply");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_FLOAT_EQ(a.xyz[1].z(), 6.0f);
  EXPECT_EQ(a.rgb[0][0], 9);
  writeTextAtomic(dir / "t.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n");
  try {
    readCloudPly(dir / "t.ply");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST(CloudEval, PrecisionCompletenessAndFScoreOnShiftedGrids) {
  // Reference: a 50x50 grid (spacing 1). Ours: the left half, shifted 0.3 up.
  PointCloud ref, ours;
  for (int y = 0; y < 50; ++y)
    for (int x = 0; x < 50; ++x) {
      ref.xyz.emplace_back(float(x), float(y), 0.0f);
      if (x < 25) ours.xyz.emplace_back(float(x), float(y), 0.3f);
    }
  const CloudEvaluation e = evaluateCloud(ours, ref, {0.2, 0.5});
  EXPECT_NEAR(e.accuracy_median, 0.3, 1e-6);
  EXPECT_NEAR(e.reference_spacing, 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(e.scores[0].precision, 0.0);
  EXPECT_DOUBLE_EQ(e.scores[1].precision, 1.0);
  EXPECT_NEAR(e.scores[1].completeness, 0.5, 1e-9);
  EXPECT_NEAR(e.scores[1].fscore, 2 * 0.5 / 1.5, 1e-9);
}

TEST(CloudFilters, VoxelGridAndStatisticalOutliers) {
  PointCloud c;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 20000; ++i) {
    c.xyz.emplace_back(u(rng), u(rng), 0.0f);
    c.normal.emplace_back(0.0f, 0.0f, 1.0f);
    c.rgb.push_back({100, 100, 100});
  }
  for (int i = 0; i < 20; ++i) {  // far outliers
    c.xyz.emplace_back(5.0f + i, 5.0f, 5.0f);
    c.normal.emplace_back(0.0f, 0.0f, 1.0f);
    c.rgb.push_back({255, 0, 0});
  }
  PointCloud f = c;
  removeStatisticalOutliers(f, 8, 2.0);
  EXPECT_LE(f.size(), 20000u);
  EXPECT_GT(f.size(), 19000u);
  for (const auto& p : f.xyz) EXPECT_LT(p.x(), 1.5f);
  voxelDownsample(f, 0.1);
  EXPECT_EQ(f.size(), 100u);  // a 10x10 grid of occupied cells in the unit square
  EXPECT_NEAR(f.normal[0].norm(), 1.0f, 1e-5f);
}

TEST(KnownCameras, RobovisionHalconAndMismatchMessages) {
  TempDir dir("known");
  writeTextAtomic(dir / "intrinsics_camera01.txt",
                  "ParGroup: Camera: Parameter;\nFocus:foc:\t0.01;\nPoly1:poly1:\t0;\nPoly2:poly2:\t0;\n"
                  "Sx:sx:\t5e-06;\nSy:sy:\t5e-06;\nCx:cx:\t320.5;\nCy:cy:\t240.25;\nImageWidth:imgw:\t640;\nImageHeight:imgh:\t480;\n");
  writeTextAtomic(dir / "extrinsics_camera01.txt", "1 0 0 0.1 0 1 0 0.2 0 0 1 0.3\n");
  const auto cams = readKnownCameras(dir.path(), "robovision");
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_EQ(cams[0].name, "image_camera01.png");
  EXPECT_NEAR(cams[0].camera.focalX(), 2000.0, 1e-9);
  EXPECT_NEAR(cams[0].camera.cx(), 320.5, 1e-12);
  EXPECT_EQ(cams[0].camera.width, 640);
  // camera -> world [R|T] becomes world -> camera: centre = T.
  EXPECT_NEAR((-cams[0].R.transpose() * cams[0].t - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 0.0, 1e-12);
  writeTextAtomic(dir / "extrinsics_camera02.txt", "1 0 0 0.1 0 1 0 0.2 0 0 1 0.3\n");  // no intrinsics
  try {
    readKnownCameras(dir.path(), "robovision");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsics_camera02.txt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readKnownCameras(dir / "nothing", "strecha"), Error);
  EXPECT_THROW(readKnownCameras(dir.path(), "bogus"), Error);
}

TEST(ViewSelection, RingOfCamerasWithoutSparsePoints) {
  // Twelve cameras on a ring looking at the origin; no sparse points: sources by frustum overlap,
  // depth range around the convergence depth; a camera looking away has an empty range.
  Reconstruction rec;
  Camera cam;
  cam.camera_id = 1;
  cam.model = CameraModel::Pinhole;
  cam.width = 640;
  cam.height = 480;
  cam.params = {600, 600, 319.5, 239.5};
  rec.cameras[1] = cam;
  for (int v = 0; v < 12; ++v) {
    const double a = 2 * M_PI * v / 12;
    const Eigen::Vector3d C(3 * std::cos(a), 3 * std::sin(a), 0.5);
    Eigen::Vector3d z = (-C).normalized();
    if (v == 11) z = C.normalized();  // looks away from the others
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1)).normalized(), y = z.cross(x);
    Eigen::Matrix3d R;
    R.row(0) = x;
    R.row(1) = y;
    R.row(2) = z;
    Image img;
    img.image_id = v + 1;
    img.camera_id = 1;
    img.name = "v" + std::to_string(v);
    img.q = Eigen::Quaterniond(R);
    img.t = -R * C;
    img.registered = true;
    rec.images[img.image_id] = img;
  }
  const auto views = denseViewsOf(rec);
  const auto plans = planViews(rec, views, ViewSelectionOptions());
  ASSERT_EQ(plans.size(), 12u);
  EXPECT_TRUE(plans[0].problem.empty()) << plans[0].problem;
  EXPECT_GT(plans[0].depth_max, 3.0);
  EXPECT_LT(plans[0].depth_min, 3.0);
  ASSERT_FALSE(plans[0].sources.empty());
  // The best sources of view 0 are its ring neighbours (views 1, 2, 10), not the opposite side.
  for (int s : plans[0].sources) EXPECT_TRUE(s == 1 || s == 2 || s == 3 || s == 9 || s == 10) << s;
  EXPECT_FALSE(plans[11].problem.empty());
  EXPECT_NE(plans[11].problem.find("depth range"), std::string::npos) << plans[11].problem;
}

namespace {

// Views along a line (a street): each sparse point is seen by 4 consecutive views, and a few by
// three views far apart.
std::vector<std::vector<int>> streetPoints(int views) {
  std::vector<std::vector<int>> points;
  for (int i = 0; i + 3 < views; ++i)
    for (int k = 0; k < 20; ++k) points.push_back({i, i + 1, i + 2, i + 3});
  for (int i = 0; i + 15 < views; ++i) points.push_back({i, i + 10, i + 15});
  return points;
}

}  // namespace

TEST(ViewClusters, StreetSplitIntoBoundedClustersThatCoverEveryView) {
  const int n = 20;
  const auto points = streetPoints(n);
  ViewClusterOptions o;
  o.max_views = 6;
  const ViewClusters vc = clusterViews(points, n, o);
  std::cout << "[ MEASURED ] street of 20 views: " << vc.clusters.size() << " clusters\n";
  ASSERT_GE(vc.clusters.size(), 4u);   // 20 views in clusters of at most 6
  EXPECT_LE(vc.clusters.size(), 8u);   // measured 4: the seams lose less than 10 % of any view's points
  std::vector<int> in_some(n, 0);
  for (const auto& c : vc.clusters) {
    EXPECT_LE(c.size(), 6u);
    EXPECT_TRUE(std::is_sorted(c.begin(), c.end()));
    for (int v : c) in_some[v] = 1;
  }
  for (int v = 0; v < n; ++v) EXPECT_TRUE(in_some[v]) << v;
  // Covered: 3 of a point's views in one cluster; every view keeps 90 % of its points covered.
  std::vector<int> seen(n, 0), got(n, 0);
  int covered = 0;
  for (const auto& p : points) {
    bool ok = false;
    for (const auto& c : vc.clusters) {
      int k = 0;
      for (int v : p) k += std::binary_search(c.begin(), c.end(), v);
      ok = ok || k >= 3;
    }
    covered += ok;
    for (int v : p) ++seen[v], got[v] += ok;
  }
  EXPECT_EQ(covered, vc.covered);
  EXPECT_EQ(vc.points, static_cast<int>(points.size()));
  for (int v = 0; v < n; ++v) EXPECT_GE(got[v], 0.9 * seen[v]) << "view " << v;
  // Small sets stay whole; a cluster smaller than a point's views is refused.
  EXPECT_EQ(clusterViews(streetPoints(5), 5, o).clusters.size(), 1u);
  o.max_views = 2;
  EXPECT_THROW(clusterViews(points, n, o), Error);
}

TEST(PatchFile, PmvsTextRoundTripAndMessages) {
  TempDir dir("patches");
  Patch a;
  a.centre = Eigen::Vector3d(0.1, -2.25, 3.0000001);
  a.normal = Eigen::Vector3d(0, 0.6, 0.8);
  a.ref = 2;
  a.good = {2, 0, 5};
  a.visible = {2, 0, 5, 7};
  a.score = 0.91f;
  Patch b = a;
  b.centre.x() = 1.0 / 3.0;
  b.ref = 1;
  b.good = {1, 2, 3};
  b.visible = b.good;
  writePatchFile(dir / "p.patch", {a, b});
  const std::string text = readTextFile(dir / "p.patch");
  EXPECT_EQ(text.rfind("PATCHES\n2\nPATCHS\n", 0), 0u) << text.substr(0, 40);
  const auto back = readPatchFile(dir / "p.patch");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].centre, a.centre);  // exact: a reused cluster gives the very same cloud
  EXPECT_EQ(back[1].centre, b.centre);
  EXPECT_EQ(back[0].normal, a.normal);
  EXPECT_EQ(back[0].good, a.good);
  EXPECT_EQ(back[0].visible, a.visible);
  EXPECT_EQ(back[0].ref, 2);
  EXPECT_FLOAT_EQ(back[0].score, 0.91f);
  writeTextAtomic(dir / "bad.patch", text.substr(0, text.size() / 2 + 10) + "x\n");
  try {
    readPatchFile(dir / "bad.patch");
    FAIL() << "a cut patch file was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.patch"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("patch 2"), std::string::npos) << e.what();
  }
  writeTextAtomic(dir / "other.patch", "ply\n");
  EXPECT_THROW(readPatchFile(dir / "other.patch"), Error);
}

namespace {

// Value noise: smooth random texture on the plane z = 0, about 40 blobs per unit.
float planeTexture(double x, double y) {
  auto h = [](int i, int j) {
    uint32_t v = static_cast<uint32_t>(i) * 73856093u ^ static_cast<uint32_t>(j) * 19349663u;  // unsigned: wraps, defined
    v = (v ^ (v >> 13)) * 0x5bd1e995u;
    return ((v ^ (v >> 15)) & 0xffff) / 65535.0f;
  };
  const double s = 40;
  const int i = static_cast<int>(std::floor(x * s)), j = static_cast<int>(std::floor(y * s));
  const float fx = static_cast<float>(x * s - i), fy = static_cast<float>(y * s - j);
  return (1 - fy) * ((1 - fx) * h(i, j) + fx * h(i + 1, j)) + fy * ((1 - fx) * h(i, j + 1) + fx * h(i + 1, j + 1));
}

DenseView lookingAtOrigin(const Eigen::Vector3d& C, int w, int h, double f) {
  DenseView v;
  v.width = w;
  v.height = h;
  v.K << f, 0, (w - 1) / 2.0, 0, f, (h - 1) / 2.0, 0, 0, 1;
  const Eigen::Vector3d z = (-C).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 1, 0)).normalized(), y = z.cross(x);
  v.R.row(0) = x;
  v.R.row(1) = y;
  v.R.row(2) = z;
  v.t = -v.R * C;
  return v;
}

}  // namespace

TEST(Pmvs, TexturedPlaneFromFourViewsWhateverTheThreads) {
  std::vector<DenseView> views;
  std::vector<cv::Mat> greys;
  for (const Eigen::Vector3d C : {Eigen::Vector3d(-0.4, -0.3, 2), Eigen::Vector3d(0.4, -0.3, 2), Eigen::Vector3d(-0.4, 0.3, 2),
                                  Eigen::Vector3d(0.4, 0.3, 2.2)}) {
    views.push_back(lookingAtOrigin(C, 240, 180, 250));
    views.back().name = "v" + std::to_string(views.size());
    cv::Mat g(180, 240, CV_32F);
    for (int y = 0; y < 180; ++y)
      for (int x = 0; x < 240; ++x) {
        const Eigen::Vector3d d = views.back().unproject(x, y, 1.0) - C;
        const Eigen::Vector3d X = C + d * (-C.z() / d.z());
        g.at<float>(y, x) = planeTexture(X.x(), X.y());
      }
    greys.push_back(g);
  }
  PmvsInput in;
  in.views = &views;
  in.greys = &greys;
  in.depth_min.assign(4, 1.5);
  in.depth_max.assign(4, 3.0);
  PmvsOptions o;
  const PmvsResult r = runPmvs(in, o, Progress());
  ASSERT_GT(r.patches.size(), 3000u);  // 4 views of 120 x 90 cells, most of them on the plane
  EXPECT_GT(r.stats.seeds, 50);
  EXPECT_EQ(r.stats.filtered.size(), 3u);
  int on_plane = 0, upright = 0;
  for (const Patch& p : r.patches) {
    on_plane += std::abs(p.centre.z()) < 0.004;  // about half a pixel at 2 m
    upright += p.normal.z() > 0.97;
    EXPECT_GE(p.good.size(), 3u);
    EXPECT_EQ(p.good.front(), p.ref);
  }
  std::cout << "[ MEASURED ] PMVS on a plane: " << r.patches.size() << " patches, " << on_plane << " within 4 mm, " << upright
            << " with normals within 14 degrees\n";
  EXPECT_GT(on_plane, 0.97 * r.patches.size());
  EXPECT_GT(upright, 0.9 * r.patches.size());
  // The same patches on one thread as on the pool.
  ThreadPool::setGlobalThreads(1);
  const PmvsResult one = runPmvs(in, o, Progress());
  ThreadPool::setGlobalThreads(0);
  ASSERT_EQ(one.patches.size(), r.patches.size());
  for (size_t i = 0; i < r.patches.size(); ++i) ASSERT_EQ(one.patches[i].centre, r.patches[i].centre) << i;
}

namespace {

// The plane's texture seen by a view, at `contrast` around mid-grey, as an 8-bit photo times
// `gain` (rounded as a camera writes it) plus Gaussian noise of `noise` grey levels.
cv::Mat planePhoto(const DenseView& v, double contrast, double gain, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> grain(0.0, noise);
  const Eigen::Vector3d C = v.center();
  cv::Mat photo(v.height, v.width, CV_8U);
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x) {
      const Eigen::Vector3d d = v.unproject(x, y, 1.0) - C;
      const Eigen::Vector3d X = C + d * (-C.z() / d.z());
      const double value = 255.0 * (0.5 + contrast * (planeTexture(X.x(), X.y()) - 0.5));
      photo.at<uchar>(y, x) = cv::saturate_cast<uchar>(gain * value + (noise > 0 ? grain(rng) : 0.0));
    }
  return photo;
}

std::vector<DenseView> planeViews() {
  std::vector<DenseView> views;
  for (const Eigen::Vector3d C : {Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(-0.4, -0.3, 2), Eigen::Vector3d(0.4, -0.3, 2),
                                  Eigen::Vector3d(0.4, 0.3, 2.2)}) {
    views.push_back(lookingAtOrigin(C, 200, 150, 220));
    views.back().name = "v" + std::to_string(views.size());
  }
  return views;
}

// PatchMatch of view 0 against the others: the share of its pixels with a depth on the plane, and
// the verdicts.
PatchMatchResult planePatchMatch(double contrast, double gain, double noise, double* on_plane, const cv::Mat* mask = nullptr) {
  const std::vector<DenseView> views = planeViews();
  std::vector<MatchingImage> images;
  for (size_t i = 0; i < views.size(); ++i) images.push_back(matchingImage(planePhoto(views[i], contrast, gain, noise, 7 + i), 0.7f, i == 0 ? 2 : 0));
  PatchMatchProblem prob;
  prob.ref = &views[0];
  prob.ref_grey = &images[0].grey;
  prob.ref_noise = images[0].noise;
  prob.ref_level = images[0].level;
  for (size_t i = 1; i < views.size(); ++i) prob.sources.push_back({&views[i], &images[i].grey, nullptr});
  prob.depth_min = 1.5;
  prob.depth_max = 3.0;
  prob.want_verdicts = true;
  prob.mask = mask;
  PatchMatchResult r = runPatchMatch(prob, PatchMatchOptions(), Progress());
  size_t good = 0;
  for (int y = 0; y < views[0].height; ++y)
    for (int x = 0; x < views[0].width; ++x) {
      const float d = r.depth.at(x, y);
      const Eigen::Vector3d X = views[0].unproject(x, y, d);
      good += d > 0 && std::abs(X.z()) < 0.01;
    }
  *on_plane = static_cast<double>(good) / r.verdicts.pixels;
  return r;
}

}  // namespace

// Pixels a mask leaves out get no depth and are said to be outside; the others match as before.
TEST(PatchMatch, MaskedPixelsAreLeftOut) {
  double whole = 0, half = 0;
  const PatchMatchResult w = planePatchMatch(0.8, 1.0, 0.0, &whole);
  cv::Mat mask(w.depth.height, w.depth.width, CV_8U, cv::Scalar(255));
  mask(cv::Rect(w.depth.width / 2, 0, w.depth.width - w.depth.width / 2, w.depth.height)) = 0;
  const PatchMatchResult h = planePatchMatch(0.8, 1.0, 0.0, &half, &mask);
  size_t masked_with_depth = 0;
  for (int y = 0; y < h.depth.height; ++y)
    for (int x = w.depth.width / 2; x < h.depth.width; ++x) masked_with_depth += h.depth.at(x, y) > 0;
  std::cout << "[ MEASURED ] plane on the plane: whole " << whole << ", left half kept " << half << "\n";
  EXPECT_EQ(masked_with_depth, 0u);
  EXPECT_EQ(h.verdicts.outside, static_cast<size_t>(cv::countNonZero(mask == 0)));
  EXPECT_GT(half, 0.45 * whole);
  EXPECT_EQ(w.verdicts.outside, 0u);
  const cv::Mat wrong(10, 10, CV_8U, cv::Scalar(255));
  double ignored = 0;
  EXPECT_THROW(planePatchMatch(0.8, 1.0, 0.0, &ignored, &wrong), Error);
}

// A dark photo matches as its bright self: the matching image is the photo stretched to its own
// range, whatever the exposure; one grey level of the photo is said in its units.
TEST(MatchingImage, SameImageForAnyExposure) {
  const DenseView v = planeViews()[0];
  const MatchingImage bright = matchingImage(planePhoto(v, 0.8, 1.0, 0.0, 1));
  const MatchingImage dark = matchingImage(planePhoto(v, 0.8, 0.25, 0.0, 1));
  const MatchingImage darker = matchingImage(planePhoto(v, 0.8, 0.1, 0.0, 1));
  EXPECT_NEAR(bright.level * 4, dark.level, 0.3 * dark.level);
  cv::Mat diff;
  cv::absdiff(bright.grey, dark.grey, diff);
  EXPECT_LT(cv::mean(diff)[0], dark.level);  // within the dark photo's rounding
  cv::absdiff(bright.grey, darker.grey, diff);
  EXPECT_LT(cv::mean(diff)[0], darker.level);
  EXPECT_NEAR(cv::mean(dark.grey)[0], cv::mean(bright.grey)[0], 0.02);
  // A black photo (two grey levels at most) is not stretched into a picture of its noise.
  cv::Mat black(50, 50, CV_8U, cv::Scalar(1));
  black(cv::Rect(0, 0, 25, 50)) = 2;
  EXPECT_LE(cv::norm(matchingImage(black).grey, cv::NORM_INF), 2.0 / 3.0 + 1e-6);
}

// The noise estimate: Gaussian noise measured within 15 % on a textured photo, hardly any on a
// clean one, and seen between the samples of a smoothed image as the matcher sees them.
TEST(MatchingImage, NoiseEstimateOnTexturedPhotos) {
  const DenseView v = planeViews()[0];
  const MatchingImage clean = matchingImage(planePhoto(v, 0.5, 1.0, 0.0, 1), 0.0f, 1);
  const MatchingImage noisy = matchingImage(planePhoto(v, 0.5, 1.0, 6.0, 1), 0.0f, 1);
  const double expected = 6.0 / (1.0 / noisy.level);  // 6 grey levels in the stretched units
  std::cout << "[ MEASURED ] noise estimate: clean " << clean.noise << ", noisy " << noisy.noise << " (true " << expected << ")\n";
  EXPECT_LT(clean.noise, 0.25 * expected);
  EXPECT_NEAR(noisy.noise, expected, 0.15 * expected);
  // Smoothed by a Gaussian of 0.7 px, white noise keeps 1 / (2 sqrt(pi) 0.7) = 0.40 of its
  // standard deviation (on a grey wall: the plane's texture is as fine as the pixels).
  const MatchingImage wall = matchingImage(planePhoto(v, 0.0, 1.0, 6.0, 1), 0.0f, 1);
  const MatchingImage smoothed = matchingImage(planePhoto(v, 0.0, 1.0, 6.0, 1), 0.7f, 2);
  EXPECT_EQ(matchingImage(planePhoto(v, 0.0, 1.0, 6.0, 1)).noise, 0.0f);  // not asked for
  EXPECT_NEAR(smoothed.noise, 0.40 * wall.noise, 0.1 * wall.noise);
}

// The same plane whatever the exposure, and each pixel without a depth says why: flat, too dark,
// or too noisy for its texture.
TEST(PatchMatch, DarkPhotosMatchAsBrightOnesAndEmptyPixelsSayWhy) {
  double bright = 0, dark = 0, faint = 0, grainy = 0, black = 0;
  const PatchMatchResult b = planePatchMatch(0.8, 1.0, 0.0, &bright);
  const PatchMatchResult d = planePatchMatch(0.8, 0.25, 0.0, &dark);
  std::cout << "[ MEASURED ] plane on the plane: bright " << bright << ", dark " << dark << "\n";
  EXPECT_GT(bright, 0.8);
  EXPECT_GT(dark, 0.95 * bright);
  EXPECT_EQ(b.verdicts.pixels, b.verdicts.matched + b.verdicts.flat + b.verdicts.dark + b.verdicts.noisy + b.verdicts.unmatched +
                                   b.verdicts.border + b.verdicts.outside);
  EXPECT_EQ(b.verdict_mask.rows, 150);
  EXPECT_EQ(static_cast<size_t>(cv::countNonZero(b.verdict_mask == 0)), b.verdicts.matched);
  // A faint texture under heavy grain: skipped as too noisy, not matched by chance.
  const PatchMatchResult n = planePatchMatch(0.03, 1.0, 8.0, &grainy);
  EXPECT_GT(n.verdicts.noisy, 0.5 * n.verdicts.pixels);
  EXPECT_LT(grainy, 0.1);
  // No texture at all: flat; the same, nearly black: too dark.
  const PatchMatchResult f = planePatchMatch(0.0, 1.0, 0.0, &faint);
  const size_t inside = f.verdicts.pixels - f.verdicts.border;
  EXPECT_GT(f.verdicts.flat, 0.9 * inside);
  const PatchMatchResult k = planePatchMatch(0.0, 0.01, 0.0, &black);
  EXPECT_GT(k.verdicts.dark, 0.9 * inside);
  EXPECT_EQ(faint + black, 0.0);
}
