#include "sfm/next_best_view.h"

#include <algorithm>
#include <set>

namespace parallax {

namespace {

uint64_t mix(uint64_t x) {  // splitmix64's finaliser
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Order-free hash of the set of an image's triangulated features (0 when it is not registered).
uint64_t stateOf(const Image& img) {
  if (!img.registered) return 0;
  uint64_t h = 1;
  for (size_t i = 0; i < img.point3d_ids.size(); ++i)
    if (img.point3d_ids[i] >= 0) h += mix(i);
  return h;
}

}  // namespace

NextBestView::NextBestView(const CorrespondenceGraph& graph) : graph_(graph) {
  for (const auto& [key, info] : graph.pairs()) {
    neighbours_[key.first].push_back(key.second);
    neighbours_[key.second].push_back(key.first);
  }
}

int NextBestView::countVisible(const Reconstruction& rec, const CorrespondenceGraph& graph, int image_id) {
  if (!graph.hasImage(image_id)) return 0;
  const Image& img = rec.images.at(image_id);
  int visible = 0;
  for (int i = 0; i < static_cast<int>(img.points2d.size()) && i < graph.numFeatures(image_id); ++i)
    for (const auto& c : graph.correspondences(image_id, i)) {
      const Image& o = rec.images.at(c.image_id);
      if (o.registered && o.point3d_ids[c.point2d_idx] >= 0) {
        ++visible;
        break;
      }
    }
  return visible;
}

std::vector<std::pair<int, int>> NextBestView::candidates(const Reconstruction& rec, const std::function<bool(int)>& skip,
                                                          int min_visible) {
  // Images whose triangulated features changed since the last call; their neighbours' counts are stale.
  std::set<int> stale;
  for (const auto& [id, img] : rec.images) {
    const uint64_t s = stateOf(img);
    auto [it, inserted] = state_.try_emplace(id, s);
    if (inserted && s == 0) {
      stale.insert(id);  // first sight of an unregistered image: count it
      continue;
    }
    if (!inserted && it->second == s) continue;
    it->second = s;
    stale.insert(id);
    if (auto n = neighbours_.find(id); n != neighbours_.end()) stale.insert(n->second.begin(), n->second.end());
  }
  for (int id : stale) {
    const auto img = rec.images.find(id);
    if (img == rec.images.end()) continue;
    if (img->second.registered) {
      visible_.erase(id);
      continue;
    }
    visible_[id] = countVisible(rec, graph_, id);
    ++recounted_;
  }
  std::vector<std::pair<int, int>> out;
  for (const auto& [id, visible] : visible_)
    if (visible >= min_visible && !skip(id)) out.push_back({visible, id});
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  return out;
}

}  // namespace parallax
