#include "matching/descriptor_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"
#include "base/option_check.h"

namespace parallax {

DescriptorMatrix toUnitFloat(const cv::Mat& desc) {
  DescriptorMatrix m(desc.rows, 128);
  for (int r = 0; r < desc.rows; ++r) {
    const uint8_t* d = desc.ptr<uint8_t>(r);
    for (int c = 0; c < 128; ++c) m(r, c) = d[c];
    const float n = m.row(r).norm();
    if (n > 0) m.row(r) /= n;
  }
  return m;
}

std::vector<FeatureMatch> matchDescriptors(const DescriptorMatrix& a, const DescriptorMatrix& b, const MatchOptions& opt) {
  opt.check();
  const Eigen::Index na = a.rows(), nb = b.rows();
  if (na < 2 || nb < 2) return {};
  constexpr Eigen::Index kBlock = 1024;  // rows per GEMM block: bounded memory (block x nb floats)
  std::vector<int> best_b(na, -1);
  std::vector<float> best_a_score(nb, -2.0f);  // best dot product seen per column
  std::vector<char> row_ok(na, 0);
  // Dot-product thresholds equivalent to the distance tests: d^2 = 2 - 2 s.
  const float min_dot = static_cast<float>(1.0 - 0.5 * opt.max_distance * opt.max_distance);
  const float ratio2 = static_cast<float>(opt.ratio * opt.ratio);
  // Row-major so that a row (one query's scores) and the running column maxima are contiguous.
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> scores;
  for (Eigen::Index r0 = 0; r0 < na; r0 += kBlock) {
    const Eigen::Index rows = std::min(kBlock, na - r0);
    scores.noalias() = a.middleRows(r0, rows) * b.transpose();
    for (Eigen::Index i = 0; i < rows; ++i) {
      const float* row = scores.data() + i * nb;
      // One pass per row: best and second best per lane (kLanes independent accumulators, which the
      // compiler turns into vector max/min), and the running column maxima for the cross-check. The
      // scan over the 8000-wide rows cost as much as the GEMM when done in four passes.
      constexpr int kLanes = 16;
      float l1[kLanes], l2[kLanes];
      std::fill(l1, l1 + kLanes, -2.0f);
      std::fill(l2, l2 + kLanes, -2.0f);
      float* col_best = best_a_score.data();
      Eigen::Index j = 0;
      for (; j + kLanes <= nb; j += kLanes)
        for (int l = 0; l < kLanes; ++l) {
          const float v = row[j + l];
          col_best[j + l] = std::max(col_best[j + l], v);
          l2[l] = std::max(l2[l], std::min(l1[l], v));
          l1[l] = std::max(l1[l], v);
        }
      for (; j < nb; ++j) {
        const float v = row[j];
        col_best[j] = std::max(col_best[j], v);
        l2[0] = std::max(l2[0], std::min(l1[0], v));
        l1[0] = std::max(l1[0], v);
      }
      // The row's best is the best lane's; its second best is that lane's second or another lane's best.
      int win = 0;
      for (int l = 1; l < kLanes; ++l)
        if (l1[l] > l1[win]) win = l;
      const float s1 = l1[win];
      float s2 = l2[win];
      for (int l = 0; l < kLanes; ++l)
        if (l != win) s2 = std::max(s2, l1[l]);
      int j1 = 0;
      while (row[j1] != s1) ++j1;
      const float d1 = std::max(0.0f, 2 - 2 * s1), d2 = std::max(0.0f, 2 - 2 * s2);
      best_b[r0 + i] = j1;
      row_ok[r0 + i] = (s1 >= min_dot && d1 <= ratio2 * d2) ? 1 : 0;
    }
  }
  return crossCheckedMatches(row_ok, best_b, best_a_score, [&](int i, int j) { return a.row(i).dot(b.row(j)); }, opt.cross_check);
}

std::vector<FeatureMatch> crossCheckedMatches(const std::vector<char>& row_ok, const std::vector<int>& best_col,
                                              const std::vector<float>& col_best, const std::function<float(int, int)>& score,
                                              bool cross_check) {
  // Which row holds each column's maximum: only needed for the rows that passed the ratio test.
  const int na = static_cast<int>(row_ok.size());
  std::vector<int> best_row(col_best.size(), -1);
  for (int i = 0; i < na; ++i)
    if (row_ok[i] && score(i, best_col[i]) >= col_best[best_col[i]] - 1e-6f) best_row[best_col[i]] = i;
  std::vector<FeatureMatch> out;
  for (int i = 0; i < na; ++i) {
    if (!row_ok[i]) continue;
    const int j = best_col[i];
    if (cross_check && best_row[j] != i) continue;
    out.emplace_back(static_cast<uint32_t>(i), static_cast<uint32_t>(j));
  }
  return out;
}

MatchDescriptors prepareForMatching(const cv::Mat& desc_u8) {
  MatchDescriptors m;
  m.bytes = desc_u8;
  if (!byteMatchingAvailable()) m.unit = toUnitFloat(desc_u8);
  return m;
}

std::vector<FeatureMatch> matchDescriptors(const MatchDescriptors& a, const MatchDescriptors& b, const MatchOptions& opt) {
  opt.check();
  const bool approximate = opt.search == NeighbourSearch::Approximate ||
                           (opt.search == NeighbourSearch::Auto && approximateSearchPays(a.bytes.rows, b.bytes.rows));
  if (approximate) {
    // The float path's unit vectors as they are (rows of 128 floats, contiguous), else made here.
    const auto unit = [](const MatchDescriptors& d, DescriptorMatrix& made) {
      const DescriptorMatrix& m = d.unit.rows() == d.bytes.rows ? d.unit : (made = toUnitFloat(d.bytes));
      return cv::Mat(static_cast<int>(m.rows()), 128, CV_32F, const_cast<float*>(m.data()));
    };
    DescriptorMatrix ma, mb;
    return matchDescriptorsApproximate(unit(a, ma), unit(b, mb), opt);
  }
  if (byteMatchingAvailable()) return matchDescriptorBytesVnni(a.bytes, b.bytes, opt);
  return matchDescriptors(a.unit, b.unit, opt);
}

void MatchOptions::check() const {
  requireBetween("match.ratio", ratio, 1e-6, 1);
  requireBetween("match.max_distance", max_distance, 1e-6, 2);
}

}  // namespace parallax
