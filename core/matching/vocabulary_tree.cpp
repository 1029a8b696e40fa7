#include "matching/vocabulary_tree.h"

#include <opencv2/core.hpp>

#include <algorithm>

#include "base/option_check.h"

namespace parallax {

VocabularyTree VocabularyTree::train(const std::vector<DescriptorMatrix>& images, const VocabularyOptions& opt) {
  opt.check();
  size_t total = 0;
  for (const auto& d : images) total += static_cast<size_t>(d.rows());
  // An even stride through every image's rows: each image contributes in proportion to its features.
  const double stride = std::max(1.0, static_cast<double>(total) / std::max(1, opt.max_training));
  std::vector<const float*> rows;
  double next = 0;
  size_t seen = 0;
  for (const auto& d : images)
    for (Eigen::Index r = 0; r < d.rows(); ++r, ++seen)
      if (static_cast<double>(seen) >= next) {
        rows.push_back(d.row(r).data());
        next += stride;
      }
  Centres data(static_cast<Eigen::Index>(rows.size()), 128);
  for (size_t i = 0; i < rows.size(); ++i) data.row(static_cast<Eigen::Index>(i)) = Eigen::Map<const Eigen::Matrix<float, 1, 128>>(rows[i]);
  VocabularyTree tree;
  tree.nodes_.push_back(Node{});
  tree.centres_.setZero(1, 128);
  std::vector<int> all(rows.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  tree.split(0, data, all, 0, opt);
  return tree;
}

void VocabularyTree::split(int node, const Centres& data, const std::vector<int>& members, int level, const VocabularyOptions& opt) {
  const int k = std::min<int>(opt.branching, static_cast<int>(members.size()));
  if (level == opt.depth || k < 2) {
    nodes_[node].word = num_words_++;
    return;
  }
  cv::Mat samples(static_cast<int>(members.size()), 128, CV_32F);
  for (size_t i = 0; i < members.size(); ++i)
    std::copy(data.row(members[i]).data(), data.row(members[i]).data() + 128, samples.ptr<float>(static_cast<int>(i)));
  cv::Mat labels, centres;
  // k-means++ seeding draws from OpenCV's thread-local generator: seeded per node, so the tree is
  // the same on every run whatever thread trains it.
  cv::theRNG().state = (static_cast<uint64_t>(opt.seed) << 32) ^ static_cast<uint64_t>(node * 2654435761u + 1);
  cv::kmeans(samples, k, labels, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.kmeans_iterations, 1e-4), 1,
             cv::KMEANS_PP_CENTERS, centres);
  const int first = static_cast<int>(nodes_.size());
  nodes_[node].first_child = first;
  nodes_[node].num_children = k;
  nodes_.resize(nodes_.size() + k);
  centres_.conservativeResize(static_cast<Eigen::Index>(nodes_.size()), 128);
  std::vector<std::vector<int>> child_members(k);
  for (int c = 0; c < k; ++c)
    for (int j = 0; j < 128; ++j) centres_(first + c, j) = centres.at<float>(c, j);
  for (size_t i = 0; i < members.size(); ++i) child_members[labels.at<int>(static_cast<int>(i))].push_back(members[i]);
  for (int c = 0; c < k; ++c) split(first + c, data, child_members[c], level + 1, opt);
}

int VocabularyTree::word(const float* d) const {
  const Eigen::Map<const Eigen::Matrix<float, 1, 128>> q(d);
  int node = 0;
  while (nodes_[node].num_children > 0) {
    const int first = nodes_[node].first_child;
    int best = first;
    float best_d = std::numeric_limits<float>::max();
    for (int c = first; c < first + nodes_[node].num_children; ++c) {
      const float dist = (centres_.row(c) - q).squaredNorm();
      if (dist < best_d) { best_d = dist; best = c; }
    }
    node = best;
  }
  return nodes_[node].word;
}

std::vector<int> VocabularyTree::words(const DescriptorMatrix& d) const {
  std::vector<int> w(static_cast<size_t>(d.rows()));
  for (Eigen::Index r = 0; r < d.rows(); ++r) w[static_cast<size_t>(r)] = word(d.row(r).data());
  return w;
}

void VocabularyOptions::check() const {
  requireAtLeast("match.vocabulary.branching", branching, 2);
  requireBetween("match.vocabulary.depth", depth, 1, 8);
  requireAtLeast("match.vocabulary.max_training", max_training, branching);
  requireAtLeast("match.vocabulary.kmeans_iterations", kmeans_iterations, 1);
}

}  // namespace parallax
