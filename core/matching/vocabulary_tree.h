#pragma once
// A vocabulary tree (Nister & Stewenius 2006): hierarchical k-means over SIFT descriptors, trained
// per project on a sample of its own descriptors. A descriptor's visual word is the leaf reached by
// descending to the nearest centre at every level.
#include <cstdint>
#include <vector>

#include "matching/descriptor_matcher.h"

namespace parallax {

struct VocabularyOptions {
  int branching = 16;            // children per node
  int depth = 3;                 // levels: up to branching^depth words
  int max_training = 120000;     // descriptors sampled (evenly over the images) for training
  int kmeans_iterations = 8;
  unsigned seed = 1;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

class VocabularyTree {
 public:
  // Trains on every image's descriptors (unit-length rows); deterministic for a given input.
  static VocabularyTree train(const std::vector<DescriptorMatrix>& images, const VocabularyOptions& options);

  int numWords() const { return num_words_; }
  int word(const float* descriptor) const;
  std::vector<int> words(const DescriptorMatrix& descriptors) const;

 private:
  struct Node {
    int first_child = -1;  // children are nodes first_child .. first_child + num_children - 1
    int num_children = 0;
    int word = -1;         // leaves only
  };
  using Centres = Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>;
  void split(int node, const Centres& data, const std::vector<int>& members, int level, const VocabularyOptions& opt);

  std::vector<Node> nodes_;
  Centres centres_;  // row k: the centre of node k
  int num_words_ = 0;
};

}  // namespace parallax
