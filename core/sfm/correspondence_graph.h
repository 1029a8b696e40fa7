#pragma once
// Feature-level correspondences between images, built from verified two-view inliers: for each
// (image, feature) the features in other images it matches. Tracks grow along this graph.
#include <map>
#include <utility>
#include <vector>

#include "io/database.h"

namespace parallax {

struct Correspondence {
  int image_id;
  int point2d_idx;
};

struct PairInfo {
  int num_inliers = 0;
  TwoViewConfig config = TwoViewConfig::Undefined;
};

class CorrespondenceGraph {
 public:
  void addImage(int image_id, int num_features);
  // inliers are (feature in a, feature in b)
  void addPair(int a, int b, const std::vector<FeatureMatch>& inliers, TwoViewConfig config);

  const std::vector<Correspondence>& correspondences(int image_id, int idx) const { return corr_.at(image_id)[idx]; }
  int numFeatures(int image_id) const { return static_cast<int>(corr_.at(image_id).size()); }
  bool hasImage(int image_id) const { return corr_.count(image_id) > 0; }
  const std::map<std::pair<int, int>, PairInfo>& pairs() const { return pairs_; }
  const std::vector<FeatureMatch>& pairInliers(int a, int b) const { return inliers_.at({a, b}); }
  std::vector<int> imageIds() const;

 private:
  std::map<int, std::vector<std::vector<Correspondence>>> corr_;
  std::map<std::pair<int, int>, PairInfo> pairs_;  // key (a, b) with a < b
  std::map<std::pair<int, int>, std::vector<FeatureMatch>> inliers_;
};

}  // namespace parallax
