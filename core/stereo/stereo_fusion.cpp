#include "stereo/stereo_fusion.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "base/option_check.h"
#include "base/thread_pool.h"
#include "base/timer.h"
#include "io/image_codec.h"
#include "mvs/fusion.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

double ms(const Timer& t) { return t.seconds() * 1000.0; }

// One keyframe, ready to be a reference or a neighbour.
struct KeyView {
  Eigen::Matrix3d R;  // world -> camera
  Eigen::Vector3d t;
  cv::Mat colour;     // 8UC3
  cv::Mat norm;       // 32F grey, zero mean, unit variance
  cv::Mat point;      // 32FC3, the 3D point of each pixel in camera coordinates
  cv::Mat trace;      // 32F covariance trace; +inf where there is no disparity
  cv::Mat seen;       // 8U visibility mask: 1 where a fused point already projects
  long valid = 0;
  double ms_stereo = 0, ms_normalise = 0;
};

std::unique_ptr<KeyView> makeView(const StereoSequence& seq, const StereoFrame& f, const StereoFusionOptions& o) {
  auto v = std::make_unique<KeyView>();
  v->R = f.R;
  v->t = f.t;
  const fs::path lp = seq.left_dir / f.left, rp = seq.right_dir / f.right;
  v->colour = readImage(lp, ImageMode::Colour);
  const cv::Mat right = readImage(rp, ImageMode::Grey);
  cv::Mat grey;
  cv::cvtColor(v->colour, grey, cv::COLOR_BGR2GRAY);
  if (grey.size() != right.size() || grey.cols != seq.rig.width || grey.rows != seq.rig.height)
    throw Error(rp.string(), "its size differs from its left photo or from the calibrated size");
  Timer t;
  const cv::Mat disparity = computeDisparity(grey, right, o.disparity);
  const int W = grey.cols, H = grey.rows;
  v->point.create(H, W, CV_32FC3);
  v->trace.create(H, W, CV_32F);
  long valid = 0;
  for (int y = 0; y < H; ++y) {
    const float* d = disparity.ptr<float>(y);
    cv::Vec3f* p = v->point.ptr<cv::Vec3f>(y);
    float* tr = v->trace.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      if (d[x] <= 0) {
        tr[x] = std::numeric_limits<float>::infinity();
        p[x] = cv::Vec3f(0, 0, 0);
        continue;
      }
      ++valid;
      const Eigen::Vector3d h = stereoPoint(seq.rig, x, y, d[x]);
      p[x] = cv::Vec3f(static_cast<float>(h.x()), static_cast<float>(h.y()), static_cast<float>(h.z()));
      tr[x] = static_cast<float>(stereoCovarianceTrace(seq.rig, o.errors, x, y, d[x]));
    }
  }
  v->valid = valid;
  v->ms_stereo = ms(t);
  t.restart();
  cv::Scalar mean, stddev;
  cv::meanStdDev(grey, mean, stddev);
  grey.convertTo(v->norm, CV_32F, 1.0 / std::max(stddev[0], 1e-6), -mean[0] / std::max(stddev[0], 1e-6));
  v->ms_normalise = ms(t);
  v->seen = cv::Mat::zeros(H, W, CV_8U);
  return v;
}

float bilinear(const cv::Mat& m, float x, float y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float ax = x - x0, ay = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

// NCC of the window around integer pixel (u, v) of a and the window around (x, y) of b (bilinear).
float ncc(const cv::Mat& a, int u, int v, const cv::Mat& b, float x, float y, int half) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int n = 0;
  for (int dy = -half; dy <= half; ++dy) {
    const float* ra = a.ptr<float>(v + dy);
    for (int dx = -half; dx <= half; ++dx) {
      const double va = ra[u + dx], vb = bilinear(b, x + dx, y + dy);
      sa += va, sb += vb, saa += va * va, sbb += vb * vb, sab += va * vb;
      ++n;
    }
  }
  const double cov = sab - sa * sb / n, va = saa - sa * sa / n, vb = sbb - sb * sb / n;
  if (va <= 1e-9 || vb <= 1e-9) return -1.0f;
  return static_cast<float>(cov / std::sqrt(va * vb));
}

struct Mark {
  int view;   // index into the window's views
  int pixel;  // y * W + x
};

struct Fused {
  Eigen::Vector3f xyz, normal;
  std::array<uint8_t, 3> rgb;
};

// A normal from the point map's neighbours of (x, y), facing the camera; in world coordinates.
Eigen::Vector3f pixelNormal(const KeyView& v, int x, int y, const Eigen::Vector3d& h) {
  const int W = v.point.cols, H = v.point.rows, s = 2;
  Eigen::Vector3d n = -h.normalized();
  if (x >= s && y >= s && x + s < W && y + s < H && std::isfinite(v.trace.at<float>(y, x - s)) && std::isfinite(v.trace.at<float>(y, x + s)) &&
      std::isfinite(v.trace.at<float>(y - s, x)) && std::isfinite(v.trace.at<float>(y + s, x))) {
    auto P = [&](int xx, int yy) { const cv::Vec3f p = v.point.at<cv::Vec3f>(yy, xx); return Eigen::Vector3d(p[0], p[1], p[2]); };
    const Eigen::Vector3d c = (P(x + s, y) - P(x - s, y)).cross(P(x, y + s) - P(x, y - s));
    if (c.norm() > 0) n = c.normalized();
    if (n.dot(h) > 0) n = -n;
  }
  return (v.R.transpose() * n).cast<float>();
}

}  // namespace

StereoKeyframeReport StereoFusionReport::mean() const {
  StereoKeyframeReport m;
  m.name = "mean";
  if (keyframes.empty()) return m;
  for (const auto& k : keyframes) {
    m.disparity += k.disparity, m.seen += k.seen, m.geometric += k.geometric, m.photometric += k.photometric, m.fused += k.fused;
    m.ms_stereo += k.ms_stereo, m.ms_normalise += k.ms_normalise, m.ms_multiview += k.ms_multiview;
    m.ms_outliers += k.ms_outliers, m.ms_voxel += k.ms_voxel;
  }
  const long n = static_cast<long>(keyframes.size());
  m.disparity /= n, m.seen /= n, m.geometric /= n, m.photometric /= n, m.fused /= n;
  m.ms_stereo /= n, m.ms_normalise /= n, m.ms_multiview /= n, m.ms_outliers /= n, m.ms_voxel /= n;
  return m;
}

nlohmann::json StereoFusionReport::toJson() const {
  auto one = [](const StereoKeyframeReport& k) {
    const double d = std::max<long>(k.disparity, 1);
    return nlohmann::json{{"name", k.name},
                          {"points", {{"disparity", k.disparity}, {"already_seen", k.seen}, {"geometric", k.geometric},
                                      {"photometric", k.photometric}, {"fused", k.fused}}},
                          {"percent_accepted", {{"geometric", 100.0 * k.geometric / d}, {"photometric", 100.0 * k.photometric / d},
                                                {"fused", 100.0 * k.fused / d}}},
                          {"ms", {{"stereo", k.ms_stereo}, {"normalisation", k.ms_normalise}, {"multiview", k.ms_multiview},
                                  {"outliers", k.ms_outliers}, {"voxel", k.ms_voxel},
                                  {"total", k.ms_stereo + k.ms_normalise + k.ms_multiview + k.ms_outliers + k.ms_voxel}}}};
  };
  nlohmann::json j;
  j["keyframes"] = keyframes.size();
  j["per_keyframe_mean"] = one(mean());
  j["per_keyframe"] = nlohmann::json::array();
  for (const auto& k : keyframes) j["per_keyframe"].push_back(one(k));
  j["points_before_final_filters"] = points_before_final;
  j["points"] = points;
  j["ms_final"] = {{"outliers", ms_final_outliers}, {"voxel", ms_final_voxel}};
  j["seconds"] = seconds;
  return j;
}

std::string StereoFusionReport::table() const {
  const StereoKeyframeReport m = mean();
  const double d = std::max<long>(m.disparity, 1);
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "Per keyframe (mean of %zu)      points   %% accepted\n"
                "  valid disparity           %9ld\n"
                "  already reconstructed     %9ld\n"
                "  geometric check           %9ld   %6.2f\n"
                "  photometric check         %9ld   %6.2f\n"
                "  fused (outliers, voxels)  %9ld   %6.2f\n"
                "Per keyframe                  ms\n"
                "  stereo matching           %8.1f\n"
                "  normalisation             %8.1f\n"
                "  multi-view                %8.1f\n"
                "  outlier removal           %8.1f\n"
                "  voxel grid                %8.1f\n"
                "  total                     %8.1f\n"
                "Whole cloud: %zu points before the final filters, %zu after\n",
                keyframes.size(), m.disparity, m.seen, m.geometric, 100.0 * m.geometric / d, m.photometric, 100.0 * m.photometric / d,
                m.fused, 100.0 * m.fused / d, m.ms_stereo, m.ms_normalise, m.ms_multiview, m.ms_outliers, m.ms_voxel,
                m.ms_stereo + m.ms_normalise + m.ms_multiview + m.ms_outliers + m.ms_voxel, points_before_final, points);
  return buf;
}

namespace {

// What one block of the reference's rows gave: points, the neighbours' pixels they used, counts.
struct FusedRows {
  std::vector<Fused> points;
  std::vector<Mark> marks;
  long seen = 0, geometric = 0, photometric = 0;
};

// What the fusion of one reference keyframe reads, shared by its blocks of rows.
struct FusionContext {
  const KeyView& ref;
  const std::vector<KeyView*>& nb;
  const StereoRig& rig;
  const StereoFusionOptions& o;
  int W, H, half;
  float t_cov;
  double t_dist2;
  Eigen::Matrix3d Rrt;  // the reference's camera -> world rotation
};

// Rows y0 .. y1 of the reference: each pixel's point, checked against the neighbours' points
// (geometric) and windows (photometric), averaged with theirs by inverse uncertainty.
void fuseRows(const FusionContext& fc, int y0, int y1, FusedRows& c) {
  const KeyView& ref = fc.ref;
  const std::vector<KeyView*>& nb = fc.nb;
  const StereoRig& rig = fc.rig;
  const StereoFusionOptions& o = fc.o;
  const int W = fc.W, H = fc.H, half = fc.half;
  const float t_cov = fc.t_cov;
  const double t_dist2 = fc.t_dist2;
  const Eigen::Matrix3d& Rrt = fc.Rrt;
  struct Hit { int k; float x, y; int ix, iy; Eigen::Vector3d Y; double w; };
  std::vector<Hit> hits;
  for (int y = y0; y < y1; ++y) {
    const float* tr = ref.trace.ptr<float>(y);
    const cv::Vec3f* pt = ref.point.ptr<cv::Vec3f>(y);
    const uint8_t* seen = ref.seen.ptr<uint8_t>(y);
    for (int x = 0; x < W; ++x) {
      if (!std::isfinite(tr[x])) continue;
      if (o.visibility_masks && seen[x]) { ++c.seen; continue; }
      if (tr[x] > t_cov) continue;
      const Eigen::Vector3d h(pt[x][0], pt[x][1], pt[x][2]);
      const Eigen::Vector3d Y = Rrt * (h - ref.t);
      hits.clear();
      for (int k = 0; k < static_cast<int>(nb.size()); ++k) {
        const KeyView& v = *nb[k];
        const Eigen::Vector3d hk = v.R * Y + v.t;
        if (hk.z() <= 0) continue;
        // Checked as the floats the window is sampled at: a double just inside the last
        // column or row can round up onto it, and the bilinear sample would read past it.
        const double ud = rig.fx * hk.x() / hk.z() + rig.cx, vd = rig.fy * hk.y() / hk.z() + rig.cy;
        const float uk = static_cast<float>(ud), vk = static_cast<float>(vd);
        if (!(uk >= half && vk >= half && uk < W - half - 1 && vk < H - half - 1)) continue;
        const int ix = static_cast<int>(std::lround(ud)), iy = static_cast<int>(std::lround(vd));
        const float trk = v.trace.at<float>(iy, ix);
        if (!(trk <= t_cov)) continue;
        const cv::Vec3f q = v.point.at<cv::Vec3f>(iy, ix);
        const Eigen::Vector3d Yk = v.R.transpose() * (Eigen::Vector3d(q[0], q[1], q[2]) - v.t);
        if ((Yk - Y).squaredNorm() > t_dist2) continue;
        hits.push_back({k, uk, vk, ix, iy, Yk, 1.0 / std::max(1e-12, double(trk))});
      }
      if (1 + static_cast<int>(hits.size()) < o.min_views) continue;
      ++c.geometric;
      double score = 0;
      const bool border = x < half || y < half || x >= W - half || y >= H - half;
      if (border) continue;
      for (const Hit& hk : hits) score += ncc(ref.norm, x, y, nb[hk.k]->norm, hk.x, hk.y, half);
      if (!hits.empty()) score /= hits.size();
      else score = 1.0;  // m = 1: nothing to compare with
      if (score < o.min_photo) continue;
      ++c.photometric;
      const double w0 = 1.0 / std::max(1e-12, double(tr[x]));
      Eigen::Vector3d sum = w0 * Y;
      const cv::Vec3b c0 = ref.colour.at<cv::Vec3b>(y, x);
      Eigen::Vector3d col = w0 * Eigen::Vector3d(c0[2], c0[1], c0[0]);
      double wsum = w0;
      for (const Hit& hk : hits) {
        sum += hk.w * hk.Y;
        const cv::Vec3b ck = nb[hk.k]->colour.at<cv::Vec3b>(hk.iy, hk.ix);
        col += hk.w * Eigen::Vector3d(ck[2], ck[1], ck[0]);
        wsum += hk.w;
        c.marks.push_back({hk.k, hk.iy * W + hk.ix});
      }
      Fused f;
      f.xyz = (sum / wsum).cast<float>();
      f.normal = pixelNormal(ref, x, y, h);
      col /= wsum;
      for (int ch = 0; ch < 3; ++ch) f.rgb[ch] = static_cast<uint8_t>(std::clamp(std::lround(col[ch]), 0L, 255L));
      c.points.push_back(f);
    }
  }
}

}  // namespace

PointCloud fuseStereoSequence(const StereoSequence& seq, const std::vector<int>& keys, const StereoFusionOptions& o,
                              const Progress& progress, StereoFusionReport& report) {
  Timer total;
  report = StereoFusionReport();
  o.check();
  for (int k : keys)
    if (k < 0 || k >= static_cast<int>(seq.frames.size()) || !seq.frames[k].has_pose)
      throw Error("stereo-rig", "keyframe " + std::to_string(k) + " has no pose");
  const int K = static_cast<int>(keys.size());
  const int m = std::min(o.neighbourhood, K);
  const int W = seq.rig.width, H = seq.rig.height, half = o.ncc_window / 2;
  const StereoRig& rig = seq.rig;
  const float t_cov = static_cast<float>(o.max_covariance_trace);
  const double t_dist2 = o.max_distance * o.max_distance;
  std::map<int, std::unique_ptr<KeyView>> cache;  // keyframe position -> view
  PointCloud cloud;
  for (int i = 0; i < K; ++i) {
    progress.check();
    // The window of m keyframes with the reference in the middle, shifted at the sequence's ends.
    const int start = std::clamp(i - m / 2, 0, K - m);
    for (auto it = cache.begin(); it != cache.end();) it = it->first < start ? cache.erase(it) : std::next(it);
    StereoKeyframeReport kr;
    kr.name = seq.frames[keys[i]].left;
    std::vector<KeyView*> nb;
    for (int j = start; j < start + m; ++j) {
      auto& slot = cache[j];
      if (!slot) slot = makeView(seq, seq.frames[keys[j]], o);
      if (j != i) nb.push_back(slot.get());
    }
    KeyView& ref = *cache[i];
    // A keyframe's stereo matching and normalisation ran once (perhaps as a neighbour): its own row counts them.
    kr.ms_stereo = ref.ms_stereo, kr.ms_normalise = ref.ms_normalise;
    kr.disparity = ref.valid;

    Timer t;
    const int rows_per_task = 8;
    const int tasks = (H + rows_per_task - 1) / rows_per_task;
    std::vector<FusedRows> chunks(tasks);
    const FusionContext fc{ref, nb, rig, o, W, H, half, t_cov, t_dist2, ref.R.transpose()};
    ThreadPool::global().parallelFor(tasks, [&](size_t task) {
      progress.check();
      fuseRows(fc, static_cast<int>(task) * rows_per_task, std::min(H, static_cast<int>(task + 1) * rows_per_task), chunks[task]);
    });
    PointCloud part;
    for (FusedRows& c : chunks) {
      kr.seen += c.seen, kr.geometric += c.geometric, kr.photometric += c.photometric;
      for (const Fused& f : c.points) part.xyz.push_back(f.xyz), part.normal.push_back(f.normal), part.rgb.push_back(f.rgb);
      if (o.visibility_masks)
        for (const Mark& mk : c.marks) nb[mk.view]->seen.data[mk.pixel] = 1;
    }
    kr.ms_multiview = ms(t);
    t.restart();
    removeRadiusOutliers(part, o.outlier_radius, o.outlier_min_neighbours);
    kr.ms_outliers = ms(t);
    t.restart();
    voxelDownsample(part, o.voxel_size);
    kr.ms_voxel = ms(t);
    kr.fused = static_cast<long>(part.size());
    cloud.xyz.insert(cloud.xyz.end(), part.xyz.begin(), part.xyz.end());
    cloud.normal.insert(cloud.normal.end(), part.normal.begin(), part.normal.end());
    cloud.rgb.insert(cloud.rgb.end(), part.rgb.begin(), part.rgb.end());
    report.keyframes.push_back(kr);
    progress.report(0.95 * (i + 1) / K, "keyframe " + std::to_string(i + 1) + " of " + std::to_string(K) + ": " +
                                            std::to_string(kr.fused) + " points");
  }
  report.points_before_final = cloud.size();
  Timer t;
  removeRadiusOutliers(cloud, o.outlier_radius, o.outlier_min_neighbours);
  report.ms_final_outliers = ms(t);
  t.restart();
  voxelDownsample(cloud, o.voxel_size);
  report.ms_final_voxel = ms(t);
  report.points = cloud.size();
  report.seconds = total.seconds();
  progress.report(1.0, std::to_string(cloud.size()) + " points");
  return cloud;
}

void StereoFusionOptions::check() const {
  disparity.check();
  requireThat(neighbourhood >= 1 && neighbourhood % 2 == 1, "stereo-rig.neighbourhood", "odd (1, 3, 5, ...)", neighbourhood);
  requireThat(ncc_window >= 3 && ncc_window % 2 == 1, "stereo-rig.ncc_window", "odd and at least 3", ncc_window);
  requirePositive("stereo-rig.max_uncertainty", max_covariance_trace);
  requirePositive("stereo-rig.max_distance", max_distance);
  requireBetween("stereo-rig.min_photo", min_photo, -1, 1);
  requireAtLeast("stereo-rig.min_views", min_views, 1);
  requireAtLeast("stereo-rig.outlier_radius", outlier_radius, 0);
  requireAtLeast("stereo-rig.outlier_min_neighbours", outlier_min_neighbours, 0);
  requireAtLeast("stereo-rig.voxel_size", voxel_size, 0);
}

}  // namespace parallax
