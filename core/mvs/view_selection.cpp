#include "mvs/view_selection.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

#include "base/option_check.h"

namespace parallax {

namespace {

double pairWeight(const DenseView& a, const DenseView& b, const Eigen::Vector3d& X, const ViewSelectionOptions& o) {
  const Eigen::Vector3d ra = a.center() - X, rb = b.center() - X;
  const double na = ra.norm(), nb = rb.norm();
  if (na <= 0 || nb <= 0) return 0;
  const double angle = std::acos(std::clamp(ra.dot(rb) / (na * nb), -1.0, 1.0)) * 180.0 / M_PI;
  if (angle < o.min_angle_deg || angle > o.max_angle_deg) return 0;
  const double w_angle = angle >= o.good_angle_deg ? 1.0 : std::pow(angle / o.good_angle_deg, 2);
  // Footprint of a pixel on the surface: depth / focal. Similar footprints match best.
  const double fa = na / a.K(0, 0), fb = nb / b.K(0, 0);
  const double r = std::min(fa, fb) / std::max(fa, fb);
  return w_angle * r * r;
}

// The point closest (least squares) to every camera's optical axis; false when they are parallel.
bool convergencePoint(const std::vector<DenseView>& views, Eigen::Vector3d* P) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& v : views) {
    const Eigen::Vector3d d = v.viewDirection();
    const Eigen::Matrix3d M = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += M;
    b += M * v.center();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A);
  if (svd.singularValues()(2) < 1e-6 * svd.singularValues()(0)) return false;
  *P = A.ldlt().solve(b);
  return true;
}

double quantile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

std::vector<ViewPlan> planViews(const Reconstruction& model, const std::vector<DenseView>& views,
                                const ViewSelectionOptions& o) {
  o.check();
  const int n = static_cast<int>(views.size());
  std::map<int, int> index_of;
  for (int i = 0; i < n; ++i) index_of[views[i].image_id] = i;
  std::vector<std::vector<double>> score(n, std::vector<double>(n, 0.0));
  std::vector<std::vector<double>> depths(n);
  for (const auto& [pid, p] : model.points) {
    std::vector<int> seen;
    for (const auto& el : p.track) {
      auto it = index_of.find(el.image_id);
      if (it != index_of.end() && std::find(seen.begin(), seen.end(), it->second) == seen.end()) seen.push_back(it->second);
    }
    for (int a : seen) {
      const double d = (views[a].R * p.xyz + views[a].t).z();
      if (d > 0) depths[a].push_back(d);
      for (int b : seen)
        if (a != b) score[a][b] += pairWeight(views[a], views[b], p.xyz, o);
    }
  }
  Eigen::Vector3d conv;
  const bool has_conv = convergencePoint(views, &conv);

  std::vector<ViewPlan> plans(n);
  for (int i = 0; i < n; ++i) {
    ViewPlan& plan = plans[i];
    const DenseView& v = views[i];
    plan.sparse_points = static_cast<int>(depths[i].size());
    double conv_depth = has_conv ? (v.R * conv + v.t).z() : -1;
    if (plan.sparse_points >= 10) {
      plan.depth_min = 0.75 * quantile(depths[i], 0.01);
      plan.depth_max = 1.33 * quantile(depths[i], 0.99);
    } else if (conv_depth > 0) {
      plan.depth_min = 0.5 * conv_depth;
      plan.depth_max = 2.0 * conv_depth;
    }
    if (!(plan.depth_max > plan.depth_min && plan.depth_min > 0)) {
      plan.problem = "its depth range is empty (no sparse points in front of the camera, and the cameras do not look at a common point)";
      continue;
    }
    // Without (enough) shared sparse points, score by the frustum overlap: a grid of the view's
    // pixels at the middle of its depth range, counted where the other view sees them.
    std::vector<double> s = score[i];
    double total = 0;
    for (double x : s) total += x;
    if (total < 5.0) {
      const double mid = std::sqrt(plan.depth_min * plan.depth_max);
      for (int gy = 0; gy < 12; ++gy)
        for (int gx = 0; gx < 16; ++gx) {
          const Eigen::Vector3d X = v.unproject((gx + 0.5) * v.width / 16.0, (gy + 0.5) * v.height / 12.0, mid);
          for (int j = 0; j < n; ++j) {
            if (j == i) continue;
            Eigen::Vector2d px;
            double d;
            if (!views[j].project(X, &px, &d)) continue;
            if (px.x() < 0 || px.y() < 0 || px.x() >= views[j].width || px.y() >= views[j].height) continue;
            s[j] += pairWeight(v, views[j], X, o);
          }
        }
    }
    std::vector<int> order;
    for (int j = 0; j < n; ++j)
      if (j != i && s[j] > 0) order.push_back(j);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return s[a] > s[b] || (s[a] == s[b] && a < b); });
    const double best = order.empty() ? 0 : s[order.front()];
    for (int j : order) {
      if (static_cast<int>(plan.sources.size()) >= o.max_sources) break;
      if (s[j] < 0.05 * best) break;
      plan.sources.push_back(j);
    }
    if (plan.sources.empty()) plan.problem = "no other view sees the same part of the scene at a usable angle";
  }
  return plans;
}

void ViewSelectionOptions::check() const {
  requireAtLeast("dense.max_sources", max_sources, 1);
  requireBetween("dense.min_angle_deg", min_angle_deg, 0, good_angle_deg);
  requireBetween("dense.good_angle_deg", good_angle_deg, min_angle_deg, max_angle_deg);
  requireBetween("dense.max_angle_deg", max_angle_deg, good_angle_deg, 180);
}

}  // namespace parallax
