#include "mvs/view_clusters.h"

#include <Eigen/Dense>
#include <algorithm>
#include <map>
#include <numeric>

#include "base/error.h"
#include "base/option_check.h"

namespace parallax {

namespace {

// Splits `views` in two balanced halves along the Fiedler vector of the normalised Laplacian of
// their co-visibility weights.
std::pair<std::vector<int>, std::vector<int>> bisect(const std::vector<int>& views, const Eigen::MatrixXd& W) {
  const int m = static_cast<int>(views.size());
  Eigen::MatrixXd A(m, m);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) A(a, b) = a == b ? 0.0 : W(views[a], views[b]);
  Eigen::VectorXd d = A.rowwise().sum();
  for (int a = 0; a < m; ++a) d(a) = 1.0 / std::sqrt(std::max(d(a), 1e-9));
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(m, m) - d.asDiagonal() * A * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(L);
  Eigen::VectorXd f = d.asDiagonal() * es.eigenvectors().col(1);
  // The sign of an eigenvector is arbitrary: fix it so the first view is on the non-positive side.
  if (f(0) > 0) f = -f;
  std::vector<int> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return f(a) < f(b); });
  std::vector<int> left, right;
  for (int k = 0; k < m; ++k) (k < m / 2 ? left : right).push_back(views[order[k]]);
  std::sort(left.begin(), left.end());
  std::sort(right.begin(), right.end());
  return {left, right};
}

}  // namespace

ViewClusters clusterViews(const std::vector<std::vector<int>>& point_views, int n, const ViewClusterOptions& o) {
  o.check();
  if (o.max_views < o.min_views || o.min_views < 2) throw Error("view clustering", "clusters must hold at least as many photos as a point needs (and 2 or more)");
  ViewClusters out;
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  std::vector<std::vector<int>> tracks;
  for (const auto& pv : point_views) {
    std::vector<int> t = pv;
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
    if (t.size() < 2) continue;
    for (size_t a = 0; a < t.size(); ++a)
      for (size_t b = a + 1; b < t.size(); ++b) W(t[a], t[b]) += 1, W(t[b], t[a]) += 1;
    tracks.push_back(std::move(t));
  }
  out.points = static_cast<int>(tracks.size());
  // 1. Recursive bisection.
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  std::vector<std::vector<int>> todo{all};
  while (!todo.empty()) {
    std::vector<int> s = std::move(todo.back());
    todo.pop_back();
    if (static_cast<int>(s.size()) <= o.max_views) {
      out.clusters.push_back(std::move(s));
      continue;
    }
    auto [l, r] = bisect(s, W);
    todo.push_back(std::move(r));
    todo.push_back(std::move(l));
  }
  std::sort(out.clusters.begin(), out.clusters.end());
  // 2. Coverage: each point needs min(min_views, its views) of its views in one cluster.
  auto inside = [](const std::vector<int>& c, int v) { return std::binary_search(c.begin(), c.end(), v); };
  auto need = [&](const std::vector<int>& t) { return std::min<int>(o.min_views, static_cast<int>(t.size())); };
  auto isCovered = [&](const std::vector<int>& t) {
    for (const auto& c : out.clusters) {
      int k = 0;
      for (int v : t) k += inside(c, v);
      if (k >= need(t)) return true;
    }
    return false;
  };
  // Per view, the share of its points covered must reach the target (CMVS's coverage ratio): a
  // point seen from views far apart need not have a cluster of its own.
  std::vector<char> covered(tracks.size(), 0);
  for (size_t i = 0; i < tracks.size(); ++i) covered[i] = isCovered(tracks[i]);
  std::vector<int> seen_by(n, 0);
  for (const auto& t : tracks)
    for (int v : t) ++seen_by[v];
  for (;;) {
    std::vector<int> got(n, 0);
    for (size_t i = 0; i < tracks.size(); ++i)
      if (covered[i])
        for (int v : tracks[i]) ++got[v];
    std::vector<char> short_of(n, 0);
    bool any = false;
    for (int v = 0; v < n; ++v)
      if (got[v] < o.coverage * seen_by[v]) short_of[v] = 1, any = true;
    if (!any) break;
    std::vector<int> open;
    for (size_t i = 0; i < tracks.size(); ++i)
      if (!covered[i] && std::any_of(tracks[i].begin(), tracks[i].end(), [&](int v) { return short_of[v]; })) open.push_back(static_cast<int>(i));
    // Gain of adding view v to cluster c: the open points it would complete.
    std::map<std::pair<int, int>, int> gain;
    for (int i : open) {
      const auto& t = tracks[i];
      for (size_t c = 0; c < out.clusters.size(); ++c) {
        if (static_cast<int>(out.clusters[c].size()) >= o.max_views) continue;
        int k = 0;
        for (int v : t) k += inside(out.clusters[c], v);
        if (k + 1 != need(t)) continue;
        for (int v : t)
          if (!inside(out.clusters[c], v)) ++gain[{static_cast<int>(c), v}];
      }
    }
    auto best = std::max_element(gain.begin(), gain.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    if (best != gain.end()) {
      auto& c = out.clusters[best->first.first];
      c.insert(std::upper_bound(c.begin(), c.end(), best->first.second), best->first.second);
    } else {
      // No cluster with room completes any open point: a new cluster of just enough of the first
      // one's views (those that see the most open points), to grow from there.
      const auto& t = tracks[open.front()];
      std::map<int, int> count;
      for (int i : open)
        for (int v : tracks[i]) ++count[v];
      std::vector<int> c = t;
      std::stable_sort(c.begin(), c.end(), [&](int a, int b) { return count[a] > count[b]; });
      c.resize(need(t));
      std::sort(c.begin(), c.end());
      out.clusters.push_back(c);
    }
    for (int i : open) covered[i] = isCovered(tracks[i]);
  }
  for (char c : covered) out.covered += c;
  return out;
}

void ViewClusterOptions::check() const {
  requireAtLeast("dense.view_clusters.min_views", min_views, 1);
  requireAtLeast("dense.max_cluster_views", max_views, min_views);
  requireBetween("dense.view_clusters.coverage", coverage, 1e-6, 1);
}

}  // namespace parallax
