#include "eval/cloud_eval.h"

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "base/thread_pool.h"
#include "geometry/point_index.h"

namespace parallax {

nlohmann::json CloudEvaluation::toJson() const {
  nlohmann::json j{{"points", ours}, {"reference_points", reference}, {"accuracy_mean", accuracy_mean},
                   {"accuracy_median", accuracy_median}, {"accuracy_p90", accuracy_p90},
                   {"completeness_median", completeness_median}, {"reference_spacing", reference_spacing}};
  for (const auto& s : scores)
    j["scores"].push_back({{"tau", s.tau}, {"precision", s.precision}, {"completeness", s.completeness}, {"fscore", s.fscore}});
  return j;
}

std::vector<double> nearestDistances(const PointCloud& from, const PointCloud& to) {
  const PointIndex index(to.xyz);
  std::vector<double> d(from.size());
  const size_t block = 8192;
  ThreadPool::global().parallelFor((from.size() + block - 1) / block, [&](size_t b) {
    for (size_t i = b * block; i < std::min(from.size(), (b + 1) * block); ++i) d[i] = index.nearestDistance(from.xyz[i]);
  });
  return d;
}

double medianSpacing(const PointCloud& cloud) {
  if (cloud.size() < 2) return 0;
  const PointIndex index(cloud.xyz);
  std::vector<double> d(cloud.size());
  ThreadPool::global().parallelFor(cloud.size(), [&](size_t i) {
    uint32_t idx[2];
    float d2[2];
    const size_t n = index.knn(cloud.xyz[i], 2, idx, d2);
    d[i] = n == 2 ? std::sqrt(d2[1]) : 0.0;
  });
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

namespace {
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}
double shareWithin(const std::vector<double>& v, double tau) {
  if (v.empty()) return 0;
  size_t n = 0;
  for (double d : v) n += d <= tau;
  return static_cast<double>(n) / v.size();
}
}  // namespace

CloudEvaluation evaluateCloudDistances(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& taus) {
  CloudEvaluation e;
  e.ours = a.size();
  e.reference = b.size();
  double sum = 0;
  for (double d : a) sum += d;
  e.accuracy_mean = a.empty() ? 0 : sum / a.size();
  e.accuracy_median = quantile(a, 0.5);
  e.accuracy_p90 = quantile(a, 0.9);
  e.completeness_median = quantile(b, 0.5);
  for (double tau : taus) {
    CloudScore s;
    s.tau = tau;
    s.precision = shareWithin(a, tau);
    s.completeness = shareWithin(b, tau);
    s.fscore = s.precision + s.completeness > 0 ? 2 * s.precision * s.completeness / (s.precision + s.completeness) : 0;
    e.scores.push_back(s);
  }
  return e;
}

CloudEvaluation evaluateCloud(const PointCloud& ours, const PointCloud& reference, const std::vector<double>& taus) {
  if (reference.size() == 0) throw Error("cloud evaluation", "the reference cloud is empty");
  CloudEvaluation e = evaluateCloudDistances(nearestDistances(ours, reference), nearestDistances(reference, ours), taus);
  e.reference_spacing = medianSpacing(reference);
  return e;
}

}  // namespace parallax
