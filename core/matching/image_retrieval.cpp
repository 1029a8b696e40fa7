#include "matching/image_retrieval.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "base/option_check.h"
#include "base/thread_pool.h"
#include "matching/pair_selection.h"

namespace parallax {

ImageIndex::ImageIndex(int num_words, const std::vector<std::vector<int>>& words) : postings_(num_words), vectors_(words.size()) {
  // Document frequency -> idf; term frequency per image; each image's vector normalised to unit length.
  std::vector<int> df(num_words, 0);
  std::vector<std::vector<std::pair<int, float>>> tf(words.size());
  for (size_t i = 0; i < words.size(); ++i) {
    std::vector<int> w = words[i];
    std::sort(w.begin(), w.end());
    for (size_t a = 0; a < w.size();) {
      size_t b = a;
      while (b < w.size() && w[b] == w[a]) ++b;
      tf[i].push_back({w[a], static_cast<float>(b - a)});
      ++df[w[a]];
      a = b;
    }
  }
  const double n = static_cast<double>(words.size());
  for (size_t i = 0; i < words.size(); ++i) {
    double norm2 = 0;
    for (auto& [w, v] : tf[i]) {
      v *= static_cast<float>(std::log(n / std::max(1, df[w])));
      norm2 += static_cast<double>(v) * v;
    }
    const float inv = norm2 > 0 ? static_cast<float>(1.0 / std::sqrt(norm2)) : 0.0f;
    for (auto& [w, v] : tf[i]) {
      v *= inv;
      if (v > 0) postings_[w].push_back({static_cast<int>(i), v});
    }
    vectors_[i] = std::move(tf[i]);
  }
}

std::vector<std::pair<int, float>> ImageIndex::mostSimilar(int i, int k) const {
  std::vector<float> score(vectors_.size(), 0.0f);
  for (const auto& [w, v] : vectors_[i])
    for (const Posting& p : postings_[w]) score[p.image] += v * p.weight;
  std::vector<std::pair<int, float>> ranked;
  for (size_t j = 0; j < score.size(); ++j)
    if (static_cast<int>(j) != i && score[j] > 0) ranked.push_back({static_cast<int>(j), score[j]});
  const size_t keep = std::min(ranked.size(), static_cast<size_t>(std::max(0, k)));
  // Ties broken by index: the same pairs on every run.
  std::partial_sort(ranked.begin(), ranked.begin() + keep, ranked.end(),
                    [](const auto& a, const auto& b) { return a.second != b.second ? a.second > b.second : a.first < b.first; });
  ranked.resize(keep);
  return ranked;
}

std::vector<std::pair<int, int>> retrievalPairs(const std::vector<DescriptorMatrix>& desc, const RetrievalOptions& opt) {
  opt.check();
  const int n = static_cast<int>(desc.size());
  const VocabularyTree tree = VocabularyTree::train(desc, opt.vocabulary);
  std::vector<std::vector<int>> words(n);
  ThreadPool::global().parallelFor(desc.size(), [&](size_t i) { words[i] = tree.words(desc[i]); });
  const ImageIndex index(tree.numWords(), words);
  std::vector<std::vector<std::pair<int, float>>> similar(n);
  ThreadPool::global().parallelFor(desc.size(), [&](size_t i) { similar[i] = index.mostSimilar(static_cast<int>(i), opt.images); });
  std::set<std::pair<int, int>> pairs;
  for (int i = 0; i < n; ++i)
    for (const auto& [j, s] : similar[i]) pairs.insert({std::min(i, j), std::max(i, j)});
  if (opt.neighbours > 0)
    for (const auto& p : selectPairs(n, PairMode::Sequential, opt.neighbours, opt.wrap)) pairs.insert(p);
  return {pairs.begin(), pairs.end()};
}

void RetrievalOptions::check() const {
  requireAtLeast("match.retrieval_images", images, 0);
  requireAtLeast("match.retrieval_neighbours", neighbours, 0);
  vocabulary.check();
}

}  // namespace parallax
