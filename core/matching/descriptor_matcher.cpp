#include "matching/descriptor_matcher.h"

#include <cmath>
#include <limits>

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
  std::vector<FeatureMatch> out;
  const Eigen::Index na = a.rows(), nb = b.rows();
  if (na < 2 || nb < 2) return out;
  constexpr Eigen::Index kBlock = 1024;  // rows per GEMM block: bounded memory (block x nb floats)
  std::vector<int> best_b(na, -1);
  std::vector<float> best_a_score(nb, -2.0f);  // best dot product seen per column
  std::vector<int> best_a(nb, -1);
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
      // Best and second best of the row: two simple passes the compiler vectorises.
      float s1 = -2;
      for (Eigen::Index j = 0; j < nb; ++j) s1 = std::max(s1, row[j]);
      int j1 = 0;
      while (row[j1] != s1) ++j1;
      float s2 = -2;
      for (Eigen::Index j = 0; j < nb; ++j) s2 = std::max(s2, j == j1 ? -2.0f : row[j]);
      // Column maxima (for the cross-check), updated row by row.
      float* col_best = best_a_score.data();
      for (Eigen::Index j = 0; j < nb; ++j) col_best[j] = std::max(col_best[j], row[j]);
      const float d1 = std::max(0.0f, 2 - 2 * s1), d2 = std::max(0.0f, 2 - 2 * s2);
      best_b[r0 + i] = j1;
      row_ok[r0 + i] = (s1 >= min_dot && d1 <= ratio2 * d2) ? 1 : 0;
    }
  }
  // Which row holds each column's maximum: only needed for the rows that passed the ratio test.
  for (Eigen::Index i = 0; i < na; ++i) {
    if (!row_ok[i]) continue;
    const int j = best_b[i];
    const float s = a.row(i).dot(b.row(j));
    if (s >= best_a_score[j] - 1e-6f) best_a[j] = static_cast<int>(i);
  }
  for (Eigen::Index i = 0; i < na; ++i) {
    if (!row_ok[i]) continue;
    const int j = best_b[i];
    if (opt.cross_check && best_a[j] != i) continue;
    out.emplace_back(static_cast<uint32_t>(i), static_cast<uint32_t>(j));
  }
  return out;
}

}  // namespace parallax
