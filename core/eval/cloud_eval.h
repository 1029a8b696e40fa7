#pragma once
// Comparing a reconstructed cloud with a reference cloud (the usual multi-view stereo benchmark
// measures): accuracy = distances from our points to the nearest reference point (mean, median,
// 90th percentile) and, per threshold tau, precision (share of our points within tau of the
// reference), completeness (share of reference points within tau of ours) and their F-score.
#include <vector>

#include <nlohmann/json.hpp>

#include "scene/point_cloud.h"

namespace parallax {

struct CloudScore {
  double tau = 0, precision = 0, completeness = 0, fscore = 0;
};

struct CloudEvaluation {
  size_t ours = 0, reference = 0;
  double accuracy_mean = 0, accuracy_median = 0, accuracy_p90 = 0;
  double completeness_median = 0;  // median distance from reference points to ours
  double reference_spacing = 0;    // median distance between neighbouring reference points (a guide for tau)
  std::vector<CloudScore> scores;
  nlohmann::json toJson() const;
};

CloudEvaluation evaluateCloud(const PointCloud& ours, const PointCloud& reference, const std::vector<double>& taus);

// The same, with the distances from our points to a known surface given as a function (accuracy),
// and reference samples of that surface (completeness).
CloudEvaluation evaluateCloudDistances(const std::vector<double>& ours_to_ref, const std::vector<double>& ref_to_ours,
                                       const std::vector<double>& taus);

// Median distance from a point of the cloud to its nearest other point.
double medianSpacing(const PointCloud& cloud);

// Distances from every point of `from` to its nearest point in `to` (in parallel).
std::vector<double> nearestDistances(const PointCloud& from, const PointCloud& to);

}  // namespace parallax
