// The next-best-view counts kept up to date equal the counts from scratch, step after step, and a
// step recounts only the images next to what changed.
#include <gtest/gtest.h>

#include <random>

#include "sfm/next_best_view.h"

using namespace parallax;

namespace {

std::vector<std::pair<int, int>> fromScratch(const Reconstruction& rec, const CorrespondenceGraph& g, int min_visible) {
  std::vector<std::pair<int, int>> out;
  for (const auto& [id, img] : rec.images) {
    if (img.registered) continue;
    const int v = NextBestView::countVisible(rec, g, id);
    if (v >= min_visible) out.push_back({v, id});
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  return out;
}

}  // namespace

TEST(NextBestView, KeptUpToDateEqualsCountingFromScratch) {
  // A chain of 40 images, each matched with its 3 successors: 200 features each, random matches.
  const int n = 40, features = 200;
  std::mt19937 rng(5);
  CorrespondenceGraph g;
  Reconstruction rec;
  for (int id = 1; id <= n; ++id) {
    g.addImage(id, features);
    Image img;
    img.image_id = id;
    img.points2d.assign(features, Eigen::Vector2d::Zero());
    img.point3d_ids.assign(features, -1);
    rec.images[id] = img;
  }
  std::uniform_int_distribution<uint32_t> f(0, features - 1);
  for (int a = 1; a <= n; ++a)
    for (int b = a + 1; b <= std::min(n, a + 3); ++b) {
      std::vector<FeatureMatch> m;
      for (int k = 0; k < 60; ++k) m.push_back({f(rng), f(rng)});
      g.addPair(a, b, m, TwoViewConfig::Calibrated);
    }
  NextBestView nbv(g);
  auto none = [](int) { return false; };
  // Register images one after another from the middle, triangulating a random share of each one's
  // features, and now and then losing some (as filtering does).
  std::vector<int> order;
  for (int k = 0; k < n; ++k) order.push_back(k % 2 ? n / 2 - k / 2 : n / 2 + 1 + k / 2);
  int steps = 0;
  for (int id : order) {
    if (id < 1 || id > n) continue;
    Image& img = rec.images.at(id);
    img.registered = true;
    for (int i = 0; i < features; ++i)
      if (rng() % 3 == 0) img.point3d_ids[i] = 1000 * id + i;
    if (steps % 4 == 3) {  // an earlier image loses a third of its points
      Image& old = rec.images.at(order[steps / 2]);
      for (int i = 0; i < features; i += 3) old.point3d_ids[i] = -1;
    }
    ++steps;
    const int before = nbv.recounted();
    ASSERT_EQ(nbv.candidates(rec, none, 5), fromScratch(rec, g, 5)) << "after registering image " << id;
    if (steps > 2) EXPECT_LE(nbv.recounted() - before, 12) << "a step recounts only the neighbours of what changed";
    if (steps == 10) {  // an image the caller skips (it failed to register) is left out, the rest as before
      auto expected = fromScratch(rec, g, 5);
      ASSERT_FALSE(expected.empty());
      const int skipped = expected.front().second;
      expected.erase(expected.begin());
      EXPECT_EQ(nbv.candidates(rec, [&](int i) { return i == skipped; }, 5), expected);
    }
  }
  EXPECT_TRUE(nbv.candidates(rec, none, 0).empty());  // every image is registered by now
}
