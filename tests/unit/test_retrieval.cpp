// Image retrieval: a vocabulary tree trained on the images' own descriptors, and an inverted file
// that ranks the images that share the most distinctive visual words.
#include <gtest/gtest.h>

#include <random>

#include "matching/image_retrieval.h"
#include "matching/pair_selection.h"

using namespace parallax;

namespace {

// Groups of images showing the same "place": each image holds 250 of its place's 400 features
// (with noise, as the same corner seen twice) and 150 features seen nowhere else.
std::vector<DescriptorMatrix> places(int groups, int per_group, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.03f);
  auto random_unit = [&] {
    Eigen::Matrix<float, 1, 128> d;
    for (int k = 0; k < 128; ++k) d(k) = u(rng) * u(rng);  // skewed like SIFT's histograms
    return Eigen::Matrix<float, 1, 128>(d.normalized());
  };
  std::vector<DescriptorMatrix> images;
  for (int g = 0; g < groups; ++g) {
    std::vector<Eigen::Matrix<float, 1, 128>> pool(400);
    for (auto& d : pool) d = random_unit();
    for (int i = 0; i < per_group; ++i) {
      DescriptorMatrix m(400, 128);
      std::vector<int> idx(400);
      std::iota(idx.begin(), idx.end(), 0);
      std::shuffle(idx.begin(), idx.end(), rng);
      for (int r = 0; r < 250; ++r) {
        Eigen::Matrix<float, 1, 128> d = pool[idx[r]];
        for (int k = 0; k < 128; ++k) d(k) = std::max(0.0f, d(k) + noise(rng));
        m.row(r) = d.normalized();
      }
      for (int r = 250; r < 400; ++r) m.row(r) = random_unit();
      images.push_back(std::move(m));
    }
  }
  return images;
}

}  // namespace

TEST(Retrieval, RanksImagesOfTheSamePlaceFirst) {
  const int groups = 10, per_group = 4;
  const auto images = places(groups, per_group, 3);
  VocabularyOptions vo;
  const VocabularyTree tree = VocabularyTree::train(images, vo);
  EXPECT_GT(tree.numWords(), 1000);
  std::vector<std::vector<int>> words;
  for (const auto& d : images) words.push_back(tree.words(d));
  const ImageIndex index(tree.numWords(), words);
  int same = 0, asked = 0;
  for (int i = 0; i < static_cast<int>(images.size()); ++i) {
    const auto top = index.mostSimilar(i, per_group - 1);
    ASSERT_EQ(top.size(), static_cast<size_t>(per_group - 1));
    for (const auto& [j, score] : top) {
      same += j / per_group == i / per_group;
      EXPECT_GT(score, 0.0f);
      EXPECT_LE(score, 1.0f + 1e-5f);
    }
    asked += per_group - 1;
  }
  // Every one of an image's three partners is found among its three best (chance: 3 of 39).
  EXPECT_GE(same, asked * 95 / 100) << same << " of " << asked;
}

TEST(Retrieval, PairsAreRetrievedPlusNeighboursAndTheSameEveryRun) {
  const auto images = places(6, 4, 5);
  RetrievalOptions ro;
  ro.images = 3;
  ro.neighbours = 1;
  const auto pairs = retrievalPairs(images, ro);
  EXPECT_EQ(retrievalPairs(images, ro), pairs);  // deterministic: the tree is seeded
  for (const auto& [i, j] : pairs) EXPECT_LT(i, j);
  // Each group of 4 has 6 pairs among itself; 23 name-order neighbours add at most 5 across groups.
  int within = 0;
  for (const auto& [i, j] : pairs) within += i / 4 == j / 4;
  EXPECT_EQ(within, 6 * 6);
  EXPECT_LE(pairs.size(), static_cast<size_t>(6 * 6 + 5));
  for (int i = 0; i + 1 < 24; ++i) EXPECT_TRUE(std::count(pairs.begin(), pairs.end(), std::make_pair(i, i + 1))) << i;
  // Far fewer than every pair once a collection grows: each image brings at most images + neighbours.
  EXPECT_LT(pairs.size(), selectPairs(24, PairMode::Exhaustive, 0).size() / 5);
}

// (The modes' names are the match stage's choices: pipeline/stages/match_stage.cpp.)
TEST(PairSelection, RefusesTheModeItDoesNotSelect) {
  EXPECT_THROW(selectPairs(5, PairMode::Retrieval, 1), std::exception);
}

TEST(PairSelection, SequenceGapsAreNamed) {
  EXPECT_TRUE(sequenceGaps({"000000.png", "000001.png", "000002.png"}).empty());
  EXPECT_TRUE(sequenceGaps({"a.png", "c.png"}).empty());  // not numbered: nothing to say
  const auto g = sequenceGaps({"000008.png", "000009.png", "000015.png", "000017.png"});
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0], "000010.png .. 000014.png missing (5 frames), between 000009.png and 000015.png");
  EXPECT_EQ(g[1], "000016.png missing (1 frame), between 000015.png and 000017.png");
}
