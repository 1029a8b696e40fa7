#include "sfm/correspondence_graph.h"

namespace parallax {

void CorrespondenceGraph::addImage(int image_id, int num_features) { corr_[image_id].resize(num_features); }

void CorrespondenceGraph::addPair(int a, int b, const std::vector<FeatureMatch>& inliers, TwoViewConfig config) {
  if (!hasImage(a) || !hasImage(b)) return;
  auto& ca = corr_[a];
  auto& cb = corr_[b];
  std::vector<FeatureMatch> kept;
  for (const auto& m : inliers) {
    if (m.first >= ca.size() || m.second >= cb.size()) continue;
    ca[m.first].push_back({b, static_cast<int>(m.second)});
    cb[m.second].push_back({a, static_cast<int>(m.first)});
    kept.push_back(m);
  }
  const auto key = a < b ? std::make_pair(a, b) : std::make_pair(b, a);
  if (a > b)
    for (auto& m : kept) std::swap(m.first, m.second);
  pairs_[key] = {static_cast<int>(kept.size()), config};
  inliers_[key] = std::move(kept);
}

std::vector<int> CorrespondenceGraph::imageIds() const {
  std::vector<int> ids;
  for (const auto& [id, c] : corr_) ids.push_back(id);
  return ids;
}

}  // namespace parallax
