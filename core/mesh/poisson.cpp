// Poisson meshing and normal estimation through Open3D, which lives in a module loaded on first
// use (mesh/open3d_api.h).
#include "mesh/poisson.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <future>
#include <thread>

#include "base/error.h"
#include "base/log.h"
#include "base/option_check.h"
#include "base/timer.h"
#include "geometry/point_index.h"
#include "mesh/open3d_api.h"

namespace parallax {

namespace {

std::vector<Eigen::Vector3d> toDouble(const std::vector<Eigen::Vector3f>& v) {
  std::vector<Eigen::Vector3d> d(v.size());
  for (size_t i = 0; i < v.size(); ++i) d[i] = v[i].cast<double>();
  return d;
}

}  // namespace

void ensureNormals(PointCloud& cloud, const std::vector<Eigen::Vector3d>& centres, const std::vector<Eigen::Vector3d>& axes,
                   int neighbours, PoissonReport& report) {
  bool usable = cloud.hasNormals();
  if (usable) {
    size_t zero = 0;
    for (const auto& n : cloud.normal) zero += n.squaredNorm() < 1e-12f;
    usable = zero < cloud.size() / 2;
  }
  if (usable) {
    report.normals_oriented_by = "cloud";
    return;
  }
  if (cloud.size() < 3) throw Error("cloud", "too few points (" + std::to_string(cloud.size()) + ") to estimate normals");
  const std::vector<Eigen::Vector3d> points = toDouble(cloud.xyz);
  std::vector<Eigen::Vector3d> normals;
  const int mst = centres.empty() ? std::min(neighbours, 12) : 0;
  if (const std::string e = open3dApi().estimate_normals(points, neighbours, mst, normals); !e.empty())
    throw Error("normal estimation", e);
  if (normals.size() != points.size()) throw Error("normal estimation", "returned " + std::to_string(normals.size()) + " normals for " + std::to_string(points.size()) + " points");
  report.normals_estimated = true;
  if (!centres.empty()) {
    // Each normal faces the nearest camera that has the point in front of it (the side a camera saw).
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d& p = points[i];
      double best = 1e300;
      Eigen::Vector3d toward = Eigen::Vector3d::Zero();
      for (size_t c = 0; c < centres.size(); ++c) {
        const Eigen::Vector3d d = centres[c] - p;
        if (!axes.empty() && axes[c].dot(-d) <= 0) continue;
        if (d.squaredNorm() < best) best = d.squaredNorm(), toward = d;
      }
      if (toward.squaredNorm() == 0) toward = centres[0] - p;
      if (normals[i].dot(toward) < 0) normals[i] = -normals[i];
    }
    report.normals_oriented_by = "cameras";
  } else {
    report.normals_oriented_by = "tangent-plane MST";
  }
  cloud.normal.resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) cloud.normal[i] = normals[i].cast<float>();
}

namespace {

// The median distance from a point to its nearest neighbour, over an even sample of the cloud.
double typicalSpacing(const PointCloud& cloud, const PointIndex& index) {
  const size_t step = std::max<size_t>(1, cloud.size() / 20000);
  std::vector<float> d;
  for (size_t i = 0; i < cloud.size(); i += step) {
    uint32_t ids[2];
    float d2[2];
    if (index.knn(cloud.xyz[i], 2, ids, d2) == 2) d.push_back(std::sqrt(d2[1]));
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

TriangleMesh poissonReconstruct(const PointCloud& cloud, const PoissonOptions& opt, const Progress& progress,
                                PoissonReport& report) {
  opt.check();
  if (cloud.size() < 10) throw Error("cloud", "has " + std::to_string(cloud.size()) + " points; a mesh needs at least 10");
  if (!cloud.hasNormals()) throw Error("cloud", "has no normals (estimate them first)");
  if (opt.depth < 4 || opt.depth > 14) throw Error("mesh.depth", "must be between 4 and 14");
  progress.report(0.0, "screened Poisson at depth " + std::to_string(opt.depth));
  Timer timer;
  const Open3dApi& api = open3dApi();  // loaded here, before the solver's thread, so a missing module is said at once
  auto points = std::make_shared<std::vector<Eigen::Vector3d>>(toDouble(cloud.xyz));
  auto normals = std::make_shared<std::vector<Eigen::Vector3d>>(toDouble(cloud.normal));
  auto colors = std::make_shared<std::vector<Eigen::Vector3d>>();
  if (cloud.hasColors()) {
    colors->resize(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i)
      (*colors)[i] = Eigen::Vector3d(cloud.rgb[i][0], cloud.rgb[i][1], cloud.rgb[i][2]) / 255.0;
  }
  const int threads = opt.threads > 0 ? opt.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  // The solver cannot be interrupted: it runs on its own thread, which owns its inputs, so a cancel
  // returns at once and the abandoned solve frees its memory when it ends.
  struct Result {
    std::string error;
    Open3dPoissonResult mesh;
  };
  auto task = std::make_shared<std::packaged_task<Result()>>([&api, points, normals, colors, opt, threads] {
    Result r;
    r.error = api.poisson(*points, *normals, *colors, opt.depth, static_cast<float>(opt.scale), opt.linear_fit, threads, r.mesh);
    return r;
  });
  std::future<Result> future = task->get_future();
  std::thread([task] { (*task)(); }).detach();
  const auto start = std::chrono::steady_clock::now();
  while (future.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
    progress.check();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    progress.report(std::min(0.8, s / (s + 20.0)), "solving (" + std::to_string(int(s)) + " s)");
  }
  Result r = future.get();
  if (!r.error.empty()) throw Error("Poisson reconstruction", r.error);
  logDebug("poisson: solve ", timer.seconds(), " s");
  if (r.mesh.triangles.empty()) throw Error("Poisson reconstruction", "produced no surface (are the normals consistent?)");
  progress.report(0.85, "trimming");
  TriangleMesh m;
  m.vertices.resize(r.mesh.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) m.vertices[i] = r.mesh.vertices[i].cast<float>();
  if (r.mesh.colors.size() == m.vertices.size() && !m.vertices.empty()) {
    m.colors.resize(m.vertices.size());
    for (size_t i = 0; i < m.vertices.size(); ++i)
      for (int a = 0; a < 3; ++a)
        m.colors[i][a] = static_cast<uint8_t>(std::clamp(r.mesh.colors[i][a] * 255.0 + 0.5, 0.0, 255.0));
  }
  m.faces = std::move(r.mesh.triangles);
  report.raw_faces = m.faces.size();

  Eigen::Vector3f lo = cloud.xyz[0], hi = cloud.xyz[0];
  for (const auto& p : cloud.xyz) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  report.cell_size = (hi - lo).maxCoeff() * opt.scale / double(1 << opt.depth);

  std::vector<bool> drop_vertex(m.vertices.size(), false);
  if (opt.trim_density > 0 && r.mesh.density.size() == m.vertices.size()) {
    std::vector<double> sorted = r.mesh.density;
    const size_t k = std::min(sorted.size() - 1, static_cast<size_t>(opt.trim_density * double(sorted.size())));
    std::nth_element(sorted.begin(), sorted.begin() + long(k), sorted.end());
    const double cut = sorted[k];
    for (size_t i = 0; i < m.vertices.size(); ++i) drop_vertex[i] = r.mesh.density[i] < cut;
  }
  if (opt.trim_distance > 0) {
    const PointIndex index(cloud.xyz);
    report.point_spacing = typicalSpacing(cloud, index);
    // Where the points lie farther apart than a cell (a large scene meshed finely, a small cloud),
    // the surface between two of them is still seen: the trim counts in spacings there.
    const float limit = static_cast<float>(opt.trim_distance * std::max(report.cell_size, report.point_spacing));
    for (size_t i = 0; i < m.vertices.size(); ++i) {
      if (i % 65536 == 0) progress.check();
      if (!drop_vertex[i] && index.nearestDistance(m.vertices[i]) > limit) drop_vertex[i] = true;
    }
  }
  // A trim drops regions, not speckles: low-support faces go only where they form a piece of the
  // surface larger than a thousandth of it (as PoissonRecon's SurfaceTrimmer keeps small islands).
  std::vector<bool> keep(m.faces.size(), true);
  {
    TriangleMesh low;
    low.vertices = m.vertices;
    std::vector<int> index;
    for (size_t f = 0; f < m.faces.size(); ++f)
      if (drop_vertex[m.faces[f][0]] || drop_vertex[m.faces[f][1]] || drop_vertex[m.faces[f][2]])
        low.faces.push_back(m.faces[f]), index.push_back(int(f));
    std::vector<int> comp;
    const size_t n = faceComponents(low, comp);
    std::vector<size_t> size(n, 0);
    for (int c : comp) ++size[c];
    const size_t min_region = std::max<size_t>(50, m.faces.size() / 1000);
    for (size_t i = 0; i < index.size(); ++i)
      if (size[comp[i]] >= min_region) keep[index[i]] = false;
  }
  m.keepFaces(keep);
  report.trimmed_faces = report.raw_faces - m.faces.size();
  logDebug("poisson: solve and trims ", timer.seconds(), " s");
  m.computeVertexNormals();
  progress.report(1.0, "mesh: " + std::to_string(m.faces.size()) + " faces");
  return m;
}

void PoissonOptions::check() const {
  requireBetween("mesh.depth", depth, 1, 16);
  requireAtLeast("mesh.scale", scale, 1);
  requireBetween("mesh.trim_density", trim_density, 0, 0.999);
  requireAtLeast("mesh.trim_distance", trim_distance, 0);
  requireAtLeast("mesh.normal_neighbours", normal_neighbours, 3);
  requireAtLeast("mesh.threads", threads, 0);
}

}  // namespace parallax
