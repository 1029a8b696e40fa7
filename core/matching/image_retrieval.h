#pragma once
// Image retrieval with an inverted file of visual words (tf-idf weights, cosine scores): which
// photos are most likely to show the same things, without matching every pair.
#include <utility>
#include <vector>

#include "matching/vocabulary_tree.h"

namespace parallax {

class ImageIndex {
 public:
  // words[i]: the visual word of every feature of image i.
  ImageIndex(int num_words, const std::vector<std::vector<int>>& words);
  // The k images most similar to image i (itself excluded), best first: (image, score in 0..1).
  std::vector<std::pair<int, float>> mostSimilar(int i, int k) const;

 private:
  struct Posting { int image; float weight; };
  std::vector<std::vector<Posting>> postings_;                // per word
  std::vector<std::vector<std::pair<int, float>>> vectors_;   // per image: (word, weight), unit length
};

struct RetrievalOptions {
  int images = 20;      // retrieved partners per image
  int neighbours = 0;   // plus this many following images in name order (photos taken in sequence)
  bool wrap = false;    // the name order closes a ring
  VocabularyOptions vocabulary;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

// Pairs (i < j) to match: each image with its most similar images and its name-order neighbours.
std::vector<std::pair<int, int>> retrievalPairs(const std::vector<DescriptorMatrix>& descriptors, const RetrievalOptions& options);

}  // namespace parallax
