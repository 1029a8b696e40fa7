#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <iterator>
#include <numeric>
#include <random>
#include <thread>
#include <tuple>

#include "base/error.h"
#include "matching/descriptor_matcher.h"
#include "matching/pair_selection.h"
#include "matching/two_view_verifier.h"
#include "unit/synthetic.h"

using namespace parallax;

namespace {
// Random descriptor bytes up to `top`; every third of b's first na rows a noisy copy of a's row.
void randomDescriptors(int na, int nb, int top, std::mt19937& rng, cv::Mat& a, cv::Mat& b) {
  std::uniform_int_distribution<int> u(0, top);
  a.create(na, 128, CV_8U);
  b.create(nb, 128, CV_8U);
  for (int i = 0; i < na; ++i)
    for (int k = 0; k < 128; ++k) a.at<uint8_t>(i, k) = static_cast<uint8_t>(u(rng));
  for (int i = 0; i < nb; ++i)
    for (int k = 0; k < 128; ++k)
      b.at<uint8_t>(i, k) = static_cast<uint8_t>(i < na && i % 3 == 0 ? std::min(255, a.at<uint8_t>(i, k) + u(rng) / 8) : u(rng));
}
}  // namespace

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

// The matcher's one-pass lane scan against a plain reference: nearest and second-nearest by full
// search, ratio and distance tests, cross-check; sizes that are not multiples of the lane width.
TEST(DescriptorMatcher, SameMatchesAsAPlainNearestNeighbourSearch) {
  std::mt19937 rng(7);
  for (const auto& [na, nb] : std::vector<std::pair<int, int>>{{1003, 517}, {37, 2100}, {2, 17}}) {
    cv::Mat a, b;
    randomDescriptors(na, nb, 40, rng, a, b);
    const DescriptorMatrix fa = toUnitFloat(a), fb = toUnitFloat(b);
    MatchOptions mo;
    mo.max_distance = 1.0;
    const auto m = matchDescriptors(fa, fb, mo);
    const Eigen::MatrixXf s = fa * fb.transpose();
    std::vector<std::pair<uint32_t, uint32_t>> expected;
    for (int i = 0; i < na; ++i) {
      int j1 = 0;
      for (int j = 1; j < nb; ++j)
        if (s(i, j) > s(i, j1)) j1 = j;
      float s2 = -2;
      for (int j = 0; j < nb; ++j)
        if (j != j1) s2 = std::max(s2, s(i, j));
      const float d1 = std::max(0.0f, 2 - 2 * s(i, j1)), d2 = std::max(0.0f, 2 - 2 * s2);
      if (s(i, j1) < 1.0f - 0.5f || d1 > 0.64f * d2) continue;
      int back = 0;
      for (int k = 1; k < na; ++k)
        if (s(k, j1) > s(back, j1)) back = k;
      if (back != i) continue;
      expected.push_back({static_cast<uint32_t>(i), static_cast<uint32_t>(j1)});
    }
    ASSERT_GT(expected.size(), 0u) << na << "x" << nb;
    ASSERT_EQ(m.size(), expected.size()) << na << "x" << nb;
    for (size_t k = 0; k < m.size(); ++k) {
      EXPECT_EQ(m[k].first, expected[k].first);
      EXPECT_EQ(m[k].second, expected[k].second);
    }
  }
}

// The 8-bit path (AVX-512 VNNI) against the same plain search, on exact integer dot products: sizes
// that are no multiple of its 4-row, 32-column and 1024-column tiles, values over 127 (the signed
// shift), duplicated rows (ties), and descriptors near SIFT's own (RootSIFT bytes up to 255).
TEST(DescriptorMatcher, EightBitPathMatchesThePlainSearchAndTheFloatPath) {
  if (!byteMatchingAvailable()) GTEST_SKIP() << "this CPU has no AVX-512 VNNI: the float path (tested above) is the one used";
  std::mt19937 rng(11);
  for (const auto& [na, nb, top] : std::vector<std::tuple<int, int, int>>{{1003, 517, 40}, {37, 2100, 255}, {2, 17, 255}, {3001, 1031, 120}}) {
    cv::Mat a, b;
    randomDescriptors(na, nb, top, rng, a, b);
    if (nb > 20) b.row(3).copyTo(b.row(nb - 1));  // a tie for row 3 of a: the ratio test refuses it
    MatchOptions mo;
    mo.max_distance = 1.0;
    const auto m = matchDescriptorBytesVnni(a, b, mo);
    // Reference: double-precision cosines from integer dot products.
    std::vector<double> na_(na), nb_(nb);
    for (int i = 0; i < na; ++i) na_[i] = cv::norm(a.row(i), cv::NORM_L2);
    for (int j = 0; j < nb; ++j) nb_[j] = cv::norm(b.row(j), cv::NORM_L2);
    auto cosine = [&](int i, int j) {
      double d = 0;
      for (int k = 0; k < 128; ++k) d += double(a.at<uint8_t>(i, k)) * b.at<uint8_t>(j, k);
      return d / (na_[i] * nb_[j]);
    };
    std::vector<std::vector<double>> s(na, std::vector<double>(nb));
    for (int i = 0; i < na; ++i)
      for (int j = 0; j < nb; ++j) s[i][j] = cosine(i, j);
    std::vector<std::pair<uint32_t, uint32_t>> expected;
    for (int i = 0; i < na; ++i) {
      int j1 = 0;
      for (int j = 1; j < nb; ++j)
        if (s[i][j] > s[i][j1]) j1 = j;
      double s2 = -2;
      for (int j = 0; j < nb; ++j)
        if (j != j1) s2 = std::max(s2, s[i][j]);
      const double d1 = std::max(0.0, 2 - 2 * s[i][j1]), d2 = std::max(0.0, 2 - 2 * s2);
      if (s[i][j1] < 0.5 || d1 > 0.64 * d2) continue;
      int back = 0;
      for (int k = 1; k < na; ++k)
        if (s[k][j1] > s[back][j1]) back = k;
      if (back != i) continue;
      expected.push_back({static_cast<uint32_t>(i), static_cast<uint32_t>(j1)});
    }
    ASSERT_GT(expected.size(), 0u) << na << "x" << nb;
    ASSERT_EQ(m.size(), expected.size()) << na << "x" << nb;
    for (size_t k = 0; k < m.size(); ++k) {
      EXPECT_EQ(m[k].first, expected[k].first) << na << "x" << nb;
      EXPECT_EQ(m[k].second, expected[k].second) << na << "x" << nb;
    }
    // The float path finds the same matches, up to its rounding in near-ties.
    const auto f = matchDescriptors(toUnitFloat(a), toUnitFloat(b), mo);
    size_t same = 0;
    for (size_t x = 0, y = 0; x < m.size() && y < f.size();) {
      if (m[x] == f[y]) ++same, ++x, ++y;
      else if (m[x].first < f[y].first) ++x;
      else ++y;
    }
    EXPECT_GE(same, 0.99 * std::max(m.size(), f.size())) << na << "x" << nb;
  }
}

// The approximate search (FLANN's kd-trees) on permuted noisy copies among distractors: nearly all
// true pairs found, nearly nothing else, the same matches on every run and thread, and the calling
// thread's OpenCV generator as it was.
TEST(DescriptorMatcher, ApproximateSearchFindsTheTruePairsTheSameEveryTime) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> u(0, 60);
  std::normal_distribution<double> noise(0, 3);
  const int n = 3000, distractors = 2000;
  cv::Mat a(n, 128, CV_8U), b(n + distractors, 128, CV_8U);
  std::vector<int> perm(n + distractors);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 128; ++k) a.at<uint8_t>(i, k) = static_cast<uint8_t>(u(rng));
  for (int i = 0; i < n + distractors; ++i)
    for (int k = 0; k < 128; ++k)
      b.at<uint8_t>(perm[i], k) = static_cast<uint8_t>(i < n ? std::clamp(a.at<uint8_t>(i, k) + noise(rng), 0.0, 255.0) : u(rng));
  MatchOptions mo;
  mo.search = NeighbourSearch::Approximate;
  const cv::RNG before = cv::theRNG();
  const MatchDescriptors da = prepareForMatching(a), db = prepareForMatching(b);
  const auto m = matchDescriptors(da, db, mo);
  EXPECT_EQ(cv::theRNG().state, before.state);
  int correct = 0;
  for (const auto& [i, j] : m) correct += perm[i] == static_cast<int>(j);
  EXPECT_GE(correct, n * 0.95) << m.size() << " matches";
  std::cout << "[ MEASURED ] approximate: " << correct << " of " << n << " true pairs, " << m.size() << " matches\n";
  EXPECT_GE(correct, 0.99 * m.size());
  // The same matches again, and on two threads at once.
  EXPECT_EQ(matchDescriptors(da, db, mo), m);
  std::vector<FeatureMatch> t1, t2;
  std::thread x([&] { t1 = matchDescriptors(da, db, mo); }), y([&] { t2 = matchDescriptors(da, db, mo); });
  x.join();
  y.join();
  EXPECT_EQ(t1, m);
  EXPECT_EQ(t2, m);
  // Against the exact search: most of its matches, and few others.
  mo.search = NeighbourSearch::Exact;
  const auto e = matchDescriptors(da, db, mo);
  std::vector<FeatureMatch> common;
  std::set_intersection(m.begin(), m.end(), e.begin(), e.end(), std::back_inserter(common));
  EXPECT_GE(common.size(), 0.95 * e.size());
  EXPECT_GE(common.size(), 0.98 * m.size());
  // Without the mutual check: at least the mutual matches.
  mo.search = NeighbourSearch::Approximate;
  mo.cross_check = false;
  EXPECT_GE(matchDescriptors(da, db, mo).size(), m.size());
}

// Which search `auto` takes: the exact one for photos of ordinary feature counts everywhere; on
// processors without VNNI the approximate one for very many features (the crossover measured by
// tests/bench/matching_nn.sh).
TEST(DescriptorMatcher, AutoTakesTheExactSearchUnlessTheTreesAreFaster) {
  EXPECT_FALSE(approximateSearchPays(8000, 8000));
  EXPECT_FALSE(approximateSearchPays(100000, 2));
  EXPECT_EQ(approximateSearchPays(40000, 40000), !byteMatchingAvailable());
}

TEST(PairSelection, ExhaustiveAndSequential) {
  EXPECT_EQ(selectPairs(5, PairMode::Exhaustive, 0).size(), 10u);
  const auto seq = selectPairs(5, PairMode::Sequential, 2);
  EXPECT_EQ(seq.size(), 7u);  // (0,1)(0,2)(1,2)(1,3)(2,3)(2,4)(3,4)
  const auto ring = selectPairs(5, PairMode::Sequential, 1, true);
  EXPECT_EQ(ring.size(), 5u);
}

// Two-view verification keeps a weak true pair (16 true matches among 36, 0.7 px noise: the
// least-support case the bounded RANSAC draws are sized for) for every seed, and rejects pairs of
// chance matches only.
TEST(TwoViewVerifier, KeepsWeakTruePairsAndRejectsChanceMatches) {
  std::mt19937 rng(5);
  const Camera cam = Camera::makeRadial(640, 480, 800);
  const test::SynthView a = test::lookAt({0, -4, 0.3}, {0, 0, 0}), b = test::lookAt({1.2, -3.8, 0.5}, {0, 0, 0});
  std::normal_distribution<double> noise(0, 0.7);
  std::uniform_real_distribution<double> ux(0, 640), uy(0, 480);
  auto pixel = [&](const test::SynthView& v, const Eigen::Vector3d& X) {
    const Eigen::Vector2d px = cam.project(test::projectNormalized(v, X));
    return Keypoint{static_cast<float>(px.x() + noise(rng)), static_cast<float>(px.y() + noise(rng)), 2.0f, 0.0f};
  };
  int kept = 0, chance_kept = 0;
  for (unsigned seed = 0; seed < 8; ++seed) {
    std::vector<Keypoint> k1, k2;
    std::vector<FeatureMatch> m;
    for (const auto& X : test::randomPoints(16, rng)) {
      k1.push_back(pixel(a, X));
      k2.push_back(pixel(b, X));
    }
    for (int i = 0; i < 20; ++i) {
      k1.push_back(Keypoint{static_cast<float>(ux(rng)), static_cast<float>(uy(rng)), 2.0f, 0.0f});
      k2.push_back(Keypoint{static_cast<float>(ux(rng)), static_cast<float>(uy(rng)), 2.0f, 0.0f});
    }
    for (int i = 0; i < 36; ++i) m.push_back({i, i});
    VerifyOptions opt;
    opt.seed = seed;
    const TwoViewGeometry g = verifyPair(k1, k2, cam, cam, m, opt);
    int true_inliers = 0;
    for (const auto& f : g.inliers) true_inliers += f.first < 16;
    if (g.config != TwoViewConfig::Degenerate && true_inliers >= 15) ++kept;
    // The same photos' chance matches alone.
    std::vector<FeatureMatch> chance;
    for (int i = 16; i < 36; ++i) chance.push_back({i, i});
    for (int i = 0; i < 10; ++i) chance.push_back({16 + i, 16 + (i + 7) % 20});
    if (verifyPair(k1, k2, cam, cam, chance, opt).config != TwoViewConfig::Degenerate) ++chance_kept;
  }
  EXPECT_EQ(kept, 8);
  EXPECT_EQ(chance_kept, 0);
}
