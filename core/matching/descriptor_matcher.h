#pragma once
// Nearest-neighbour descriptor matching by blocked GEMM on unit-length float descriptors:
// one matrix product per block of rows gives all dot products; ratio test + mutual cross-check.
#include <Eigen/Core>
#include <vector>

#include <opencv2/core.hpp>

#include "io/database.h"

namespace parallax {

using DescriptorMatrix = Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>;

struct MatchOptions {
  double ratio = 0.8;          // Lowe's ratio on distances
  double max_distance = 0.7;   // on unit vectors (Euclidean), as COLMAP's default
  bool cross_check = true;
};

DescriptorMatrix toUnitFloat(const cv::Mat& desc_u8);
std::vector<FeatureMatch> matchDescriptors(const DescriptorMatrix& a, const DescriptorMatrix& b, const MatchOptions& opt);

}  // namespace parallax
