// Approximate nearest neighbours (FLANN's randomized kd-trees, Muja & Lowe 2009) for photos with
// very many features: the exact search costs na x nb dot products, a tree search about
// (na + nb) x checks. Where each pays is measured by tests/bench/matching_nn.sh (approximateSearchPays).
#include <opencv2/flann.hpp>

#include "matching/descriptor_matcher.h"

namespace parallax {

namespace {

// Four trees, 64 leaves checked: nine in ten of the exact search's matches up to 40,000 features;
// fewer checks lose matches faster than they save time, more trees cost more for the same
// (docs/benchmarks.md, "Approximate matching").
constexpr int kTrees = 4;
constexpr int kChecks = 64;

// The kd-trees' build draws from the calling thread's OpenCV generator: seeded for every build, so
// that a pair gets the same matches in any task and on any thread, and given back its state after,
// so that nothing else drawing from it on this thread sees a difference. (`points` must outlive it.)
void buildIndex(cv::flann::Index& index, const cv::Mat& points) {
  const cv::RNG saved = cv::theRNG();
  cv::theRNG() = cv::RNG(0x5eed);
  index.build(points, cv::flann::KDTreeIndexParams(kTrees));
  cv::theRNG() = saved;
}

}  // namespace

bool approximateSearchPays(int na, int nb) {
  // tests/bench/matching_nn.sh (figures in docs/benchmarks.md, "Approximate matching"): the trees
  // never catch the exact 8-bit kernel below the 100,000 features a photo may have; they pass the
  // exact float search near 20,000.
  if (byteMatchingAvailable()) return false;
  constexpr double kCrossover = 20000.0;
  return static_cast<double>(na) * nb > kCrossover * kCrossover;
}

std::vector<FeatureMatch> matchDescriptorsApproximate(const cv::Mat& a, const cv::Mat& b, const MatchOptions& opt) {
  if (a.rows < 2 || b.rows < 2) return {};
  CV_Assert(a.type() == CV_32F && b.type() == CV_32F && a.cols == 128 && b.cols == 128);
  const cv::flann::SearchParams search(kChecks);
  cv::flann::Index in_b, in_a;
  buildIndex(in_b, b);
  cv::Mat nn, dist;  // the two nearest columns of each row, squared distances
  in_b.knnSearch(a, nn, dist, 2, search);
  const float max_d2 = static_cast<float>(opt.max_distance * opt.max_distance);
  const float ratio2 = static_cast<float>(opt.ratio * opt.ratio);
  std::vector<int> best(a.rows, -1);
  for (int i = 0; i < a.rows; ++i) {
    const int j = nn.at<int>(i, 0);
    const float d1 = dist.at<float>(i, 0), d2 = dist.at<float>(i, 1);
    if (j >= 0 && j < b.rows && d1 <= max_d2 && d1 <= ratio2 * d2) best[i] = j;
  }
  std::vector<FeatureMatch> out;
  if (!opt.cross_check) {
    for (int i = 0; i < a.rows; ++i)
      if (best[i] >= 0) out.emplace_back(static_cast<uint32_t>(i), static_cast<uint32_t>(best[i]));
    return out;
  }
  // The mutual check: the nearest row of each column some row chose, searched the other way.
  std::vector<int> cols;
  std::vector<int> slot(b.rows, -1);
  for (int i = 0; i < a.rows; ++i)
    if (best[i] >= 0 && slot[best[i]] < 0) {
      slot[best[i]] = static_cast<int>(cols.size());
      cols.push_back(best[i]);
    }
  if (cols.empty()) return out;
  cv::Mat queries(static_cast<int>(cols.size()), 128, CV_32F);
  for (size_t k = 0; k < cols.size(); ++k) b.row(cols[k]).copyTo(queries.row(static_cast<int>(k)));
  cv::Mat back, back_dist;
  buildIndex(in_a, a);
  in_a.knnSearch(queries, back, back_dist, 1, search);
  for (int i = 0; i < a.rows; ++i)
    if (best[i] >= 0 && back.at<int>(slot[best[i]], 0) == i) out.emplace_back(static_cast<uint32_t>(i), static_cast<uint32_t>(best[i]));
  return out;
}

}  // namespace parallax
