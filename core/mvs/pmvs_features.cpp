#include "mvs/pmvs_features.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "base/option_check.h"

namespace parallax {

namespace {

// The strongest `per_cell` 3x3 local maxima of |response| in each cell, above `min_response`.
void keepCellMaxima(const cv::Mat& response, int type, const SeedFeatureOptions& o, float min_response,
                    std::vector<SeedFeature>* out) {
  const int W = response.cols, H = response.rows;
  for (int cy = 0; cy < H; cy += o.cell)
    for (int cx = 0; cx < W; cx += o.cell) {
      std::vector<std::pair<float, cv::Point>> found;
      for (int y = std::max(cy, 1); y < std::min(cy + o.cell, H - 1); ++y)
        for (int x = std::max(cx, 1); x < std::min(cx + o.cell, W - 1); ++x) {
          const float v = std::abs(response.at<float>(y, x));
          if (v < min_response) continue;
          bool peak = true;
          for (int dy = -1; dy <= 1 && peak; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
              if ((dx || dy) && std::abs(response.at<float>(y + dy, x + dx)) >= v) { peak = false; break; }
          if (peak) found.push_back({v, {x, y}});
        }
      const size_t k = std::min<size_t>(o.per_cell, found.size());
      std::partial_sort(found.begin(), found.begin() + k, found.end(), [](const auto& a, const auto& b) {
        return a.first != b.first ? a.first > b.first : (a.second.y != b.second.y ? a.second.y < b.second.y : a.second.x < b.second.x);
      });
      for (size_t i = 0; i < k; ++i) out->push_back({static_cast<float>(found[i].second.x), static_cast<float>(found[i].second.y), type});
    }
}

}  // namespace

std::vector<SeedFeature> detectSeedFeatures(const cv::Mat& grey, const SeedFeatureOptions& o) {
  std::vector<SeedFeature> out;
  cv::Mat harris;
  cv::cornerHarris(grey, harris, 3, 3, 0.06);
  cv::Mat positive = cv::max(harris, 0.0);  // corners only, not edges (negative response)
  keepCellMaxima(positive, 0, o, o.min_harris, &out);
  // DoG between sigma 1 and 2 (PMVS: a single scale at its working resolution).
  cv::Mat g1, g2;
  cv::GaussianBlur(grey, g1, cv::Size(), 1.0);
  cv::GaussianBlur(grey, g2, cv::Size(), 2.0);
  cv::Mat dog = g1 - g2;
  keepCellMaxima(dog, 1, o, o.min_dog, &out);
  return out;
}

void SeedFeatureOptions::check() const {
  requireAtLeast("dense.pmvs_features.cell", cell, 2);
  requireAtLeast("dense.pmvs_features.per_cell", per_cell, 1);
  requireAtLeast("dense.pmvs_features.min_harris", min_harris, 0);
  requireAtLeast("dense.pmvs_features.min_dog", min_dog, 0);
}

}  // namespace parallax
