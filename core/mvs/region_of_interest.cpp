#include "mvs/region_of_interest.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "scene/model_upright.h"

namespace parallax {

namespace {

constexpr double kReachOfCameraDistance = 0.75;  // points nearer the focus than this x the cameras' distance
constexpr double kMinConvergence = 0.05;  // smallest eigenvalue of the axes' normal equations, per camera
constexpr double kPad = 0.1;              // of the box's extent, on each side

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// The least-squares point nearest every optical axis, and how well the axes pin it (the smallest
// eigenvalue of sum(I - d d^T) / n: 0 for parallel axes, 2/3 for axes from every direction).
Eigen::Vector3d convergence(const std::vector<Eigen::Vector3d>& centres, const std::vector<Eigen::Vector3d>& dirs, double* how_well) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < centres.size(); ++i) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - dirs[i] * dirs[i].transpose();
    A += P;
    b += P * centres[i];
  }
  *how_well = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(A / double(centres.size())).eigenvalues()(0);
  return A.ldlt().solve(b);
}

}  // namespace

RegionEstimate estimateRegionOfInterest(const Reconstruction& rec) {
  RegionEstimate r;
  std::vector<Eigen::Vector3d> centres, dirs, points;
  for (const auto& [id, img] : rec.images)
    if (img.registered) centres.push_back(img.center()), dirs.push_back(img.R().row(2).transpose());
  for (const auto& [id, p] : rec.points) points.push_back(p.xyz);
  if (centres.size() < 3 || points.size() < 20) {
    r.why = "too few cameras or points to tell what was photographed";
    return r;
  }
  double how_well = 0;
  r.focus = convergence(centres, dirs, &how_well);
  if (how_well < kMinConvergence) {
    r.why = "the cameras do not converge on one object (their viewing directions are nearly parallel)";
    return r;
  }
  std::vector<double> cam_dist;
  for (const auto& c : centres) cam_dist.push_back((c - r.focus).norm());
  const double reach = kReachOfCameraDistance * percentile(cam_dist, 0.5);
  const UprightEstimate up = uprightOfModel(rec);
  // The points near the focus, in the upright frame; with a floor, only what stands on it.
  const double lift = 0.02 * reach;
  std::vector<double> xs, ys, zs;
  for (const auto& p : points) {
    if ((p - r.focus).norm() > reach) continue;
    const Eigen::Vector3d q = up.rotation * (p - up.origin);
    if (up.floor && q.z() < lift) continue;
    xs.push_back(q.x()), ys.push_back(q.y()), zs.push_back(q.z());
  }
  if (xs.size() < 20) {
    r.why = "too few points near the point the cameras converge on";
    return r;
  }
  Eigen::Vector3d lo(percentile(xs, 0.01), percentile(ys, 0.01), up.floor ? 0.0 : percentile(zs, 0.01));
  Eigen::Vector3d hi(percentile(xs, 0.99), percentile(ys, 0.99), percentile(zs, 0.99));
  const Eigen::Vector3d pad = (kPad * (hi - lo)).cwiseMax(lift);
  lo -= pad, hi += pad;
  if (up.floor) lo.z() = -lift;  // the floor under the object, not below it
  r.box.axes = up.rotation;
  r.box.size = hi - lo;
  r.box.centre = up.origin + up.rotation.transpose() * (0.5 * (lo + hi));
  for (const auto& p : points) r.points_inside += r.box.contains(p);
  r.found = true;
  r.why = std::string("around the point ") + std::to_string(centres.size()) + " cameras converge on" +
          (up.floor ? ", standing on the floor found under it" : "");
  return r;
}

}  // namespace parallax
