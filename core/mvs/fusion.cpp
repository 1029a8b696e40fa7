#include "mvs/fusion.h"

#include <cmath>
#include <unordered_map>


#include "base/option_check.h"
#include "base/thread_pool.h"
#include "geometry/point_index.h"

namespace parallax {

namespace {

struct ViewGeom {
  Eigen::Matrix3f R, K, K_inv;
  Eigen::Vector3f t;
};

ViewGeom geomOf(const DenseView& v) {
  return {v.R.cast<float>(), v.K.cast<float>(), v.K.inverse().cast<float>(), v.t.cast<float>()};
}

}  // namespace

PointCloud fuseDepthMaps(const std::vector<FusionInput>& in, const FusionOptions& o, const Progress& progress) {
  o.check();
  const size_t n = in.size();
  std::vector<ViewGeom> g(n);
  std::vector<std::vector<uint8_t>> used(n);
  for (size_t i = 0; i < n; ++i) {
    g[i] = geomOf(*in[i].view);
    used[i].assign(static_cast<size_t>(in[i].depth->width) * in[i].depth->height, 0);
  }
  const float cos_normal = static_cast<float>(std::cos(o.max_normal_deg * M_PI / 180.0));
  const float max_reproj2 = static_cast<float>(o.max_reproj_px * o.max_reproj_px);
  PointCloud cloud;
  for (size_t r = 0; r < n; ++r) {
    progress.check();
    const DepthMap& D = *in[r].depth;
    const NormalMap& N = *in[r].normal;
    const ViewGeom& gr = g[r];
    const Eigen::Matrix3f Rt = gr.R.transpose();
    for (int y = 0; y < D.height; ++y)
      for (int x = 0; x < D.width; ++x) {
        const size_t pi = static_cast<size_t>(y) * D.width + x;
        const float d = D.depth[pi];
        if (d <= 0 || used[r][pi]) continue;
        const Eigen::Vector3f Xc = d * (gr.K_inv * Eigen::Vector3f(float(x), float(y), 1.0f));
        const Eigen::Vector3f X = Rt * (Xc - gr.t);
        const Eigen::Vector3f nw = Rt * Eigen::Vector3f(N.at(x, y)[0], N.at(x, y)[1], N.at(x, y)[2]);
        Eigen::Vector3f sum_x = X, sum_n = nw;
        const cv::Vec3b c0 = in[r].colour->at<cv::Vec3b>(y, x);
        Eigen::Vector3f sum_c(c0[2], c0[1], c0[0]);
        int count = 1;
        struct Hit { size_t view, pixel; };
        Hit hits[32];
        int nhits = 0;
        for (int s : in[r].sources) {
          const ViewGeom& gs = g[s];
          const Eigen::Vector3f Xs = gs.R * X + gs.t;
          if (Xs.z() <= 0) continue;
          const Eigen::Vector3f q = gs.K * Xs;
          const int u = static_cast<int>(std::lround(q.x() / q.z())), v = static_cast<int>(std::lround(q.y() / q.z()));
          const DepthMap& Ds = *in[s].depth;
          if (u < 0 || v < 0 || u >= Ds.width || v >= Ds.height) continue;
          const size_t si = static_cast<size_t>(v) * Ds.width + u;
          const float ds = Ds.depth[si];
          if (ds <= 0 || used[s][si]) continue;
          if (std::abs(ds - Xs.z()) > o.max_depth_error * ds) continue;
          const float* ns = in[s].normal->at(u, v);
          const Eigen::Vector3f nsw = gs.R.transpose() * Eigen::Vector3f(ns[0], ns[1], ns[2]);
          if (nsw.dot(nw) < cos_normal) continue;
          // The source's own point, back in the reference view.
          const Eigen::Vector3f Xsw = gs.R.transpose() * (ds * (gs.K_inv * Eigen::Vector3f(float(u), float(v), 1.0f)) - gs.t);
          const Eigen::Vector3f back = gr.K * (gr.R * Xsw + gr.t);
          const float ex = back.x() / back.z() - x, ey = back.y() / back.z() - y;
          if (ex * ex + ey * ey > max_reproj2) continue;
          sum_x += Xsw;
          sum_n += nsw;
          const cv::Vec3b cs = in[s].colour->at<cv::Vec3b>(v, u);
          sum_c += Eigen::Vector3f(cs[2], cs[1], cs[0]);
          ++count;
          if (nhits < 32) hits[nhits++] = {static_cast<size_t>(s), si};
        }
        if (count < o.min_views) continue;
        used[r][pi] = 1;
        for (int h = 0; h < nhits; ++h) used[hits[h].view][hits[h].pixel] = 1;
        cloud.xyz.push_back(sum_x / float(count));
        const float nn = sum_n.norm();
        cloud.normal.push_back(nn > 0 ? Eigen::Vector3f(sum_n / nn) : nw);
        const Eigen::Vector3f c = sum_c / float(count);
        cloud.rgb.push_back({static_cast<uint8_t>(std::lround(c.x())), static_cast<uint8_t>(std::lround(c.y())),
                             static_cast<uint8_t>(std::lround(c.z()))});
      }
    progress.report(static_cast<double>(r + 1) / n, "fused " + in[r].view->name);
  }
  return cloud;
}


void removeStatisticalOutliers(PointCloud& cloud, int k, double std_ratio) {
  const size_t n = cloud.size();
  if (n < static_cast<size_t>(k) + 1) return;
  const PointIndex tree(cloud.xyz);
  std::vector<double> mean_dist(n);
  ThreadPool::global().parallelFor((n + 4095) / 4096, [&](size_t b) {
    std::vector<uint32_t> idx(k + 1);
    std::vector<float> d2(k + 1);
    for (size_t i = b * 4096; i < std::min(n, (b + 1) * 4096); ++i) {
      const size_t found = tree.knn(cloud.xyz[i], k + 1, idx.data(), d2.data());
      double s = 0;
      for (size_t j = 1; j < found; ++j) s += std::sqrt(d2[j]);
      mean_dist[i] = found > 1 ? s / (found - 1) : 0;
    }
  });
  double mean = 0, sq = 0;
  for (double d : mean_dist) { mean += d; sq += d * d; }
  mean /= n;
  const double sd = std::sqrt(std::max(0.0, sq / n - mean * mean));
  std::vector<bool> keep(n);
  for (size_t i = 0; i < n; ++i) keep[i] = mean_dist[i] <= mean + std_ratio * sd;
  cloud.filter(keep);
}

void voxelDownsample(PointCloud& cloud, double voxel) {
  if (voxel <= 0 || cloud.size() == 0) return;
  struct Acc { Eigen::Vector3d x = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero(), c = Eigen::Vector3d::Zero(); int count = 0; size_t first = 0; };
  std::unordered_map<uint64_t, Acc> cells;
  cells.reserve(cloud.size() / 2);
  auto key = [&](const Eigen::Vector3f& p) {
    const int64_t ix = static_cast<int64_t>(std::floor(p.x() / voxel)), iy = static_cast<int64_t>(std::floor(p.y() / voxel)),
                  iz = static_cast<int64_t>(std::floor(p.z() / voxel));
    return (static_cast<uint64_t>(ix & 0x1FFFFF) << 42) | (static_cast<uint64_t>(iy & 0x1FFFFF) << 21) | static_cast<uint64_t>(iz & 0x1FFFFF);
  };
  std::vector<uint64_t> order;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const uint64_t k = key(cloud.xyz[i]);
    auto [it, fresh] = cells.try_emplace(k);
    if (fresh) { it->second.first = i; order.push_back(k); }
    Acc& a = it->second;
    a.x += cloud.xyz[i].cast<double>();
    if (cloud.hasNormals()) a.n += cloud.normal[i].cast<double>();
    if (cloud.hasColors()) a.c += Eigen::Vector3d(cloud.rgb[i][0], cloud.rgb[i][1], cloud.rgb[i][2]);
    ++a.count;
  }
  PointCloud out;
  out.reserve(order.size());
  for (uint64_t k : order) {  // first-seen order: deterministic
    const Acc& a = cells[k];
    out.xyz.push_back((a.x / a.count).cast<float>());
    if (cloud.hasNormals()) out.normal.push_back(a.n.norm() > 0 ? Eigen::Vector3f(a.n.normalized().cast<float>()) : cloud.normal[a.first]);
    if (cloud.hasColors()) {
      const Eigen::Vector3d c = a.c / a.count;
      out.rgb.push_back({static_cast<uint8_t>(std::lround(c.x())), static_cast<uint8_t>(std::lround(c.y())), static_cast<uint8_t>(std::lround(c.z()))});
    }
  }
  cloud = std::move(out);
}

void removeRadiusOutliers(PointCloud& cloud, double radius, int min_neighbours) {
  if (radius <= 0 || min_neighbours <= 0 || cloud.size() == 0) return;
  // A hash grid of cells one radius wide: a point's neighbours lie in the 27 cells around its own.
  auto cellOf = [&](const Eigen::Vector3f& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / radius)), static_cast<int>(std::floor(p.y() / radius)),
                           static_cast<int>(std::floor(p.z() / radius)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<uint64_t>(c.x() & 0x1FFFFF) << 42) | (static_cast<uint64_t>(c.y() & 0x1FFFFF) << 21) | static_cast<uint64_t>(c.z() & 0x1FFFFF);
  };
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
  cells.reserve(cloud.size() / 4 + 1);
  for (size_t i = 0; i < cloud.size(); ++i) cells[key(cellOf(cloud.xyz[i]))].push_back(static_cast<uint32_t>(i));
  const float r2 = static_cast<float>(radius * radius);
  std::vector<bool> keep(cloud.size(), false);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.xyz[i];
    const Eigen::Vector3i c = cellOf(p);
    int found = 0;
    for (int dz = -1; dz <= 1 && found < min_neighbours; ++dz)
      for (int dy = -1; dy <= 1 && found < min_neighbours; ++dy)
        for (int dx = -1; dx <= 1 && found < min_neighbours; ++dx) {
          auto it = cells.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells.end()) continue;
          for (uint32_t j : it->second)
            if (j != i && (cloud.xyz[j] - p).squaredNorm() <= r2 && ++found >= min_neighbours) break;
        }
    keep[i] = found >= min_neighbours;
  }
  cloud.filter(keep);
}

void FusionOptions::check() const {
  requireAtLeast("dense.min_views", min_views, 1);
  requirePositive("dense.max_depth_error", max_depth_error);
  requireBetween("dense.max_normal_deg", max_normal_deg, 1e-6, 180);
  requirePositive("dense.max_reproj_px", max_reproj_px);
}

}  // namespace parallax
