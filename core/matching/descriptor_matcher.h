#pragma once
// Nearest-neighbour descriptor matching: all dot products of two photos' descriptors (a blocked
// float GEMM on unit-length vectors, or exact 8-bit products where the CPU has AVX-512 VNNI) or,
// for photos with very many features, FLANN's kd-trees; then Lowe's ratio test and the mutual
// cross-check.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/database.h"

namespace parallax {

using DescriptorMatrix = Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>;

// How each descriptor's nearest ones in the other photo are found: by comparing it with every one
// (exact), by FLANN's kd-trees (approximate: a few % of the matches missed, for photos with very
// many features), or whichever this CPU does faster for the two photos' feature counts (auto).
enum class NeighbourSearch { Auto, Exact, Approximate };

struct MatchOptions {
  double ratio = 0.8;          // Lowe's ratio on distances
  double max_distance = 0.7;   // on unit vectors (Euclidean), as COLMAP's default
  bool cross_check = true;     // keep a match only when it is each side's best
  NeighbourSearch search = NeighbourSearch::Auto;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

DescriptorMatrix toUnitFloat(const cv::Mat& desc_u8);
std::vector<FeatureMatch> matchDescriptors(const DescriptorMatrix& a, const DescriptorMatrix& b, const MatchOptions& opt);

// Both paths' last step: rows that passed the ratio test, each with its best column, kept when they
// are their column's best row too (with cross_check). score(i, j) recomputes a row's best score the
// way the scan did, to compare with col_best (the best score of each column over all rows).
std::vector<FeatureMatch> crossCheckedMatches(const std::vector<char>& row_ok, const std::vector<int>& best_col,
                                              const std::vector<float>& col_best, const std::function<float(int, int)>& score,
                                              bool cross_check);

// Exact 8-bit dot products with AVX-512 VNNI (descriptor_matcher_vnni.cpp), about 4 times the float
// GEMM's rate; chosen at run time, so a generic build gets it on CPUs that have it.
bool byteMatchingAvailable();
// Only where byteMatchingAvailable(): the same tests as matchDescriptors on the stored bytes.
std::vector<FeatureMatch> matchDescriptorBytesVnni(const cv::Mat& a_u8, const cv::Mat& b_u8, const MatchOptions& opt);

// The same tests with approximate nearest neighbours (approximate_matcher.cpp): unit-length float
// descriptors (n x 128 CV_32F).
std::vector<FeatureMatch> matchDescriptorsApproximate(const cv::Mat& a_f32, const cv::Mat& b_f32, const MatchOptions& opt);
// Whether the approximate search is the faster one on this CPU for photos with na and nb features
// (measured; the figures are at its definition).
bool approximateSearchPays(int na, int nb);

// One photo's descriptors, ready for whichever path this CPU takes.
struct MatchDescriptors {
  cv::Mat bytes;          // n x 128 CV_8U, as stored (the 8-bit path)
  DescriptorMatrix unit;  // unit-length floats (the float path only)
};
MatchDescriptors prepareForMatching(const cv::Mat& desc_u8);
std::vector<FeatureMatch> matchDescriptors(const MatchDescriptors& a, const MatchDescriptors& b, const MatchOptions& opt);

}  // namespace parallax
