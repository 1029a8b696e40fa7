#include "matching/two_view_verifier.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "base/option_check.h"

namespace parallax {

namespace {
std::vector<FeatureMatch> masked(const std::vector<FeatureMatch>& m, const cv::Mat& mask) {
  std::vector<FeatureMatch> out;
  if (mask.empty()) return out;
  for (size_t i = 0; i < m.size(); ++i)
    if (mask.at<uchar>(static_cast<int>(i))) out.push_back(m[i]);
  return out;
}

cv::UsacParams usacParams(const VerifyOptions& opt, double threshold, int max_iterations) {
  cv::UsacParams p;
  p.confidence = opt.confidence;
  p.maxIterations = max_iterations;
  p.threshold = threshold;
  p.loMethod = cv::LOCAL_OPTIM_INNER_LO;
  p.score = cv::SCORE_METHOD_MSAC;
  p.sampler = cv::SAMPLING_UNIFORM;
  p.isParallel = false;  // pairs already run in parallel
  p.randomGeneratorState = static_cast<int>(opt.seed);
  return p;
}
}  // namespace

TwoViewGeometry verifyPair(const std::vector<Keypoint>& k1, const std::vector<Keypoint>& k2, const Camera& c1,
                           const Camera& c2, const std::vector<FeatureMatch>& matches, const VerifyOptions& opt) {
  opt.check();
  TwoViewGeometry g;
  g.config = TwoViewConfig::Degenerate;
  if (static_cast<int>(matches.size()) < opt.min_inliers) return g;
  // A pair is kept only with a fundamental matrix supported by at least `need` matches. Were there
  // one, a random 7-match sample would be all its inliers with odds of at least (need / n)^7 per
  // draw, and be missed after k draws with odds (1 - (need / n)^7)^k: RANSAC's own confidence rule,
  // applied to the least support that passes, bounds the draws worth making, times kSlack (with
  // noisy matches not every all-inlier sample's model gathers that support: 1 lost three of the
  // temple's marginal pairs, 15 or 16 inliers of 28 to 39; 3 changed no pair of any data set). A
  // pair that passes stops earlier anyway (its inlier ratio is higher); a hopeless one (78 of the
  // temple's 120 pairs: 13 to 30 chance matches) stops here instead of at up to 10,000 draws.
  constexpr double kSlack = 4;
  const double n = static_cast<double>(matches.size());
  const double need = std::max<double>(opt.min_inliers, opt.min_inlier_ratio * n);
  const double p_all_inliers = std::pow(need / n, 7);
  int draws = opt.max_iterations;
  if (p_all_inliers >= 1.0) draws = static_cast<int>(kSlack);
  else if (p_all_inliers > 1e-12)
    draws = static_cast<int>(std::min<double>(opt.max_iterations, kSlack * std::ceil(std::log(1.0 - opt.confidence) / std::log1p(-p_all_inliers))));
  std::vector<cv::Point2d> p1, p2, n1, n2;
  p1.reserve(matches.size());
  for (const auto& m : matches) {
    p1.emplace_back(k1[m.first].x, k1[m.first].y);
    p2.emplace_back(k2[m.second].x, k2[m.second].y);
  }
  cv::Mat maskF;
  cv::Mat F;
  try {
    F = cv::findFundamentalMat(p1, p2, maskF, usacParams(opt, opt.max_error, draws));
  } catch (const cv::Exception&) {
    return g;
  }
  if (F.empty() || F.rows != 3) return g;
  auto inF = masked(matches, maskF);
  const int nF = static_cast<int>(inF.size());
  if (nF < opt.min_inliers || nF < opt.min_inlier_ratio * matches.size()) return g;
  cv::cv2eigen(cv::Mat(F.rowRange(0, 3)), g.F);

  int nE = 0;
  std::vector<FeatureMatch> inE;
  if (c1.has_prior_focal && c2.has_prior_focal) {
    for (size_t i = 0; i < matches.size(); ++i) {
      const Eigen::Vector2d a = c1.unproject({p1[i].x, p1[i].y}), b = c2.unproject({p2[i].x, p2[i].y});
      n1.emplace_back(a.x(), a.y());
      n2.emplace_back(b.x(), b.y());
    }
    const double f = 0.5 * (c1.focalX() + c2.focalX());
    cv::Mat maskE;
    try {
      cv::Mat E = cv::findEssentialMat(n1, n2, 1.0, cv::Point2d(0, 0), cv::USAC_MAGSAC, opt.confidence,
                                       opt.max_error / f, maskE);
      if (!E.empty() && E.rows >= 3) {
        inE = masked(matches, maskE);
        nE = static_cast<int>(inE.size());
        cv::cv2eigen(cv::Mat(E.rowRange(0, 3)), g.E);
      }
    } catch (const cv::Exception&) {
    }
  }

  cv::Mat maskH;
  try {
    cv::Mat H = cv::findHomography(p1, p2, maskH, usacParams(opt, opt.max_error, opt.max_iterations));
    if (!H.empty()) cv::cv2eigen(H, g.H);
  } catch (const cv::Exception&) {
  }
  const int nH = maskH.empty() ? 0 : cv::countNonZero(maskH);

  // Calibrated when E explains nearly as many matches as F (COLMAP's rule of thumb).
  if (nE > 0 && nE >= 0.95 * nF) {
    g.config = TwoViewConfig::Calibrated;
    g.inliers = std::move(inE);
  } else {
    g.config = TwoViewConfig::Uncalibrated;
    g.inliers = std::move(inF);
  }
  if (nH > opt.planar_ratio * static_cast<double>(g.inliers.size())) g.config = TwoViewConfig::PlanarOrPanoramic;
  return g;
}

void VerifyOptions::check() const {
  requirePositive("match.max_error", max_error);
  requireThat(confidence > 0 && confidence < 1, "match.confidence", "between 0 and 1 (both excluded)", confidence);
  requireAtLeast("match.max_iterations", max_iterations, 1);
  requireAtLeast("match.min_inliers", min_inliers, 0);
  requireBetween("match.min_inlier_ratio", min_inlier_ratio, 0, 1);
  requireAtLeast("match.planar_ratio", planar_ratio, 0);
}

}  // namespace parallax
