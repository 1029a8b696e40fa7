#include <gtest/gtest.h>

#include <random>

#include "matching/descriptor_matcher.h"
#include "matching/pair_selection.h"

using namespace parallax;

TEST(DescriptorMatcher, FindsPermutedNoisyCopiesAndRejectsAmbiguous) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> u(0, 60);
  std::normal_distribution<double> noise(0, 3);
  const int n = 1500;
  cv::Mat a(n, 128, CV_8U), b(n, 128, CV_8U);
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 128; ++k) a.at<uint8_t>(i, k) = static_cast<uint8_t>(u(rng));
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 128; ++k)
      b.at<uint8_t>(perm[i], k) = static_cast<uint8_t>(std::clamp(a.at<uint8_t>(i, k) + noise(rng), 0.0, 255.0));
  // Make row 0 of b ambiguous: an exact duplicate of another row, so the ratio test must reject it.
  b.row(perm[1]).copyTo(b.row(perm[0]));
  const auto m = matchDescriptors(toUnitFloat(a), toUnitFloat(b), MatchOptions{});
  int correct = 0;
  for (const auto& [i, j] : m) correct += perm[i] == static_cast<int>(j);
  EXPECT_GT(correct, n * 0.95);
  EXPECT_EQ(correct, static_cast<int>(m.size()));
  for (const auto& [i, j] : m) EXPECT_NE(static_cast<int>(j), perm[0]);
}

TEST(PairSelection, ExhaustiveAndSequential) {
  EXPECT_EQ(selectPairs(5, PairMode::Exhaustive, 0).size(), 10u);
  const auto seq = selectPairs(5, PairMode::Sequential, 2);
  EXPECT_EQ(seq.size(), 7u);  // (0,1)(0,2)(1,2)(1,3)(2,3)(2,4)(3,4)
  const auto ring = selectPairs(5, PairMode::Sequential, 1, true);
  EXPECT_EQ(ring.size(), 5u);
}
