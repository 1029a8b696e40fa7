#include "mvs/view_mask.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "io/image_codec.h"

namespace parallax {

namespace {

// Depth along the view's axis (linear in the point, so a box's extremes are at its corners).
double depthOf(const DenseView& view, const Eigen::Vector3d& x) { return view.R.row(2).dot(x) + view.t.z(); }

}  // namespace

cv::Mat boxSilhouette(const DenseView& view, const OrientedBox& box, int margin_px) {
  std::vector<cv::Point> hull_in;
  for (const Eigen::Vector3d& c : box.corners()) {
    Eigen::Vector2d px;
    double d;
    // A corner behind the camera (or nearly) projects nowhere useful: the box may fill the view.
    if (!view.project(c, &px, &d) || d <= 1e-6 * box.size.norm()) return cv::Mat();
    const double limit = 1e6;  // keeps the integer pixels finite for corners near the image plane
    hull_in.emplace_back(static_cast<int>(std::clamp(px.x(), -limit, limit)), static_cast<int>(std::clamp(px.y(), -limit, limit)));
  }
  std::vector<cv::Point> hull;
  cv::convexHull(hull_in, hull);
  cv::Mat mask(view.height, view.width, CV_8U, cv::Scalar(0));
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  if (margin_px > 0)
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * margin_px + 1, 2 * margin_px + 1)));
  return mask;
}

namespace {
constexpr double kLeastBackgroundShare = 0.02;  // of the photo outside the silhouette: less, the rim stands in
constexpr double kLeastKeptShare = 0.02;        // of the silhouette the cut must keep to be believed
constexpr double kRimShare = 0.04;            // of the photo's shorter side
constexpr int kCutIterations = 4;
constexpr int kCutGrowPx = 3;
}  // namespace

cv::Mat cutBackground(const cv::Mat& photo_bgr, const cv::Mat& silhouette, bool* cut) {
  *cut = false;
  if (photo_bgr.empty() || silhouette.empty() || photo_bgr.size() != silhouette.size()) return silhouette;
  const double inside = cv::countNonZero(silhouette), total = double(silhouette.total());
  if (inside <= 0) return silhouette;
  const bool fills_photo = total - inside < kLeastBackgroundShare * total;
  const double scale = std::min(1.0, double(kCutWorkingSize) / std::max(photo_bgr.cols, photo_bgr.rows));
  cv::Mat small, seed;
  cv::resize(photo_bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::resize(silhouette, seed, small.size(), 0, 0, cv::INTER_NEAREST);
  cv::Mat labels(seed.size(), CV_8U, cv::Scalar(cv::GC_BGD));
  labels.setTo(cv::GC_PR_FGD, seed);
  if (fills_photo) {
    // No certain background to learn from: the photo's rim, where a centred object seldom reaches,
    // is taken for probable background.
    const int rim = std::max(2, static_cast<int>(kRimShare * std::min(labels.cols, labels.rows)));
    cv::Mat inner(labels.size(), CV_8U, cv::Scalar(255));
    inner(cv::Rect(rim, rim, labels.cols - 2 * rim, labels.rows - 2 * rim)).setTo(0);
    labels.setTo(cv::GC_PR_BGD, inner);
  }
  cv::Mat bgd_model, fgd_model;
  cv::grabCut(small, labels, cv::Rect(), bgd_model, fgd_model, kCutIterations, cv::GC_INIT_WITH_MASK);
  cv::Mat object = (labels == cv::GC_FGD) | (labels == cv::GC_PR_FGD);
  cv::resize(object, object, silhouette.size(), 0, 0, cv::INTER_LINEAR);
  object = object > 127;
  const int grow = kCutGrowPx + static_cast<int>(std::ceil(1.0 / scale));
  cv::dilate(object, object, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
  object &= silhouette;
  if (cv::countNonZero(object) < kLeastKeptShare * inside) return silhouette;
  *cut = true;
  return object;
}

bool clipDepthRangeToBox(const DenseView& view, const OrientedBox& box, double* depth_min, double* depth_max) {
  double lo = 1e300, hi = -1e300;
  for (const Eigen::Vector3d& c : box.corners()) {
    const double d = depthOf(view, c);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  if (hi <= 0) return false;  // wholly behind the camera
  const double pad = 0.02 * (hi - lo);
  const double new_min = lo > 0 ? std::max(*depth_min, lo - pad) : *depth_min;
  const double new_max = std::min(*depth_max, hi + pad);
  if (!(new_max > new_min)) return false;
  *depth_min = new_min;
  *depth_max = new_max;
  const cv::Mat silhouette = boxSilhouette(view, box, 0);
  return silhouette.empty() || cv::countNonZero(silhouette) > 0;
}

std::filesystem::path viewMaskDir(const std::filesystem::path& workspace) { return workspace / "masks"; }

std::filesystem::path viewMaskPath(const std::filesystem::path& workspace, const std::string& view) {
  return viewMaskDir(workspace) / (view + ".png");
}

cv::Mat readViewMask(const std::filesystem::path& workspace, const std::string& view) {
  const std::filesystem::path file = viewMaskPath(workspace, view);
  return std::filesystem::exists(file) ? readImage(file, ImageMode::Grey) : cv::Mat();
}

}  // namespace parallax
