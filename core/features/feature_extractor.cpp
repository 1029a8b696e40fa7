#include "features/feature_extractor.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "base/option_check.h"

namespace parallax {

namespace {

// RootSIFT (Arandjelovic & Zisserman 2012): L1-normalise, square root; the result has unit L2 norm.
// Quantised to bytes as 512 * value, the scale COLMAP uses for its uint8 SIFT descriptors.
cv::Mat quantize(const cv::Mat& desc_f, bool root) {
  cv::Mat out(desc_f.rows, 128, CV_8U);
  for (int r = 0; r < desc_f.rows; ++r) {
    const float* d = desc_f.ptr<float>(r);
    float v[128];
    if (root) {
      double l1 = 0;
      for (int i = 0; i < 128; ++i) l1 += std::abs(d[i]);
      const double inv = l1 > 0 ? 1.0 / l1 : 0;
      for (int i = 0; i < 128; ++i) v[i] = static_cast<float>(std::sqrt(std::abs(d[i]) * inv));
    } else {
      double l2 = 0;
      for (int i = 0; i < 128; ++i) l2 += double(d[i]) * d[i];
      const double inv = l2 > 0 ? 1.0 / std::sqrt(l2) : 0;
      for (int i = 0; i < 128; ++i) v[i] = static_cast<float>(d[i] * inv);
    }
    uint8_t* o = out.ptr<uint8_t>(r);
    for (int i = 0; i < 128; ++i) o[i] = static_cast<uint8_t>(std::min(255.0f, std::round(512.0f * v[i])));
  }
  return out;
}

// Linear stretch of the 1st..99th percentile to 0..255 (8-bit grey in, 8-bit grey out).
cv::Mat stretchContrast(const cv::Mat& grey) {
  if (grey.type() != CV_8U) return grey;
  int hist[256] = {0};
  for (int y = 0; y < grey.rows; ++y) {
    const uint8_t* row = grey.ptr<uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) ++hist[row[x]];
  }
  const double total = static_cast<double>(grey.total());
  int lo = 0, hi = 255;
  double acc = 0;
  for (int v = 0; v < 256; ++v) {
    acc += hist[v];
    if (acc >= 0.01 * total) { lo = v; break; }
  }
  acc = 0;
  for (int v = 255; v >= 0; --v) {
    acc += hist[v];
    if (acc >= 0.01 * total) { hi = v; break; }
  }
  if (hi - lo < 8 || (lo <= 2 && hi >= 253)) return grey;  // flat, or already full range
  cv::Mat out;
  const double gain = 255.0 / (hi - lo);
  grey.convertTo(out, CV_8U, gain, -gain * lo);
  return out;
}

// One detection at the given contrast threshold (the AKAZE threshold scaled alike).
void detect(const cv::Mat& work, const FeatureOptions& opt, double contrast, std::vector<cv::KeyPoint>* kps, cv::Mat* desc) {
  kps->clear();
  *desc = cv::Mat();
  auto sift = cv::SIFT::create(opt.max_features, 3, contrast, opt.edge_threshold, 1.6);
  switch (opt.type) {
    case FeatureType::Sift:
      sift->detectAndCompute(work, cv::noArray(), *kps, *desc);
      break;
    case FeatureType::Asift: {
      // Affine simulation multiplies the detections; cap each simulated view so the total stays bounded.
      auto base = cv::SIFT::create(std::max(500, opt.max_features / 8), 3, contrast, opt.edge_threshold, 1.6);
      auto asift = cv::AffineFeature::create(base, 3, 0, 1.41421356, 72.0);
      asift->detectAndCompute(work, cv::noArray(), *kps, *desc);
      break;
    }
    case FeatureType::Akaze: {
      auto akaze = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, static_cast<float>(0.0008 * contrast / 0.02));
      akaze->detect(work, *kps);
      for (auto& k : *kps) k.size = std::max(k.size, 2.0f);
      sift->compute(work, *kps, *desc);
      break;
    }
  }
}

// Drops the detections (at the detection scale) whose full-resolution pixel the mask leaves out.
void dropMasked(const cv::Mat& mask, double scale, std::vector<cv::KeyPoint>* kps, cv::Mat* desc) {
  std::vector<cv::KeyPoint> kept;
  cv::Mat kept_desc;
  for (size_t i = 0; i < kps->size(); ++i) {
    const cv::Point2f& p = (*kps)[i].pt;
    const int x = std::clamp(static_cast<int>(std::lround((p.x + 0.5) * scale - 0.5)), 0, mask.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround((p.y + 0.5) * scale - 0.5)), 0, mask.rows - 1);
    if (!mask.at<uint8_t>(y, x)) continue;
    kept.push_back((*kps)[i]);
    kept_desc.push_back(desc->row(static_cast<int>(i)));
  }
  kps->swap(kept);
  *desc = kept_desc;
}

}  // namespace

ImageFeatures extractFeatures(const cv::Mat& image, const FeatureOptions& opt, const cv::Mat* mask) {
  opt.check();
  if (mask && (mask->cols != image.cols || mask->rows != image.rows || mask->type() != CV_8U))
    throw Error("features", "the mask is not the photo's size");
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else grey = image;

  if (opt.normalize_contrast) grey = stretchContrast(grey);
  const int long_side = std::max(grey.cols, grey.rows);
  double scale = 1.0;  // full-res = (small + 0.5) * scale - 0.5
  cv::Mat work = grey;
  if (opt.max_image_size > 0 && long_side > opt.max_image_size) {
    scale = static_cast<double>(long_side) / opt.max_image_size;
    cv::resize(grey, work, cv::Size(), 1.0 / scale, 1.0 / scale, cv::INTER_AREA);
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detect(work, opt, opt.contrast_threshold, &kps, &desc);
  // Faint textures (a white statue, a dim room, a black background) give few features at the usual
  // threshold, however the photo is stretched: such a photo is searched again at a half and a
  // quarter of it, as one would by hand.
  for (double t = 0.5 * opt.contrast_threshold; opt.adapt_contrast && t >= 0.24 * opt.contrast_threshold; t *= 0.5) {
    if (static_cast<int>(kps.size()) >= std::min(opt.max_features, 8000) / 16) break;
    detect(work, opt, t, &kps, &desc);
  }
  if (mask) dropMasked(*mask, scale, &kps, &desc);
  // Keep the strongest responses when a detector returned more than asked for.
  if (static_cast<int>(kps.size()) > opt.max_features && opt.max_features > 0) {
    std::vector<int> order(kps.size());
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + opt.max_features, order.end(),
                      [&](int a, int b) { return kps[a].response > kps[b].response; });
    order.resize(opt.max_features);
    std::vector<cv::KeyPoint> k2;
    cv::Mat d2(opt.max_features, desc.cols, desc.type());
    for (int i = 0; i < opt.max_features; ++i) {
      k2.push_back(kps[order[i]]);
      desc.row(order[i]).copyTo(d2.row(i));
    }
    kps.swap(k2);
    desc = d2;
  }
  ImageFeatures out;
  if (desc.empty()) {
    out.descriptors = cv::Mat(0, 128, CV_8U);
    return out;
  }
  if (desc.type() != CV_32F) desc.convertTo(desc, CV_32F);
  out.descriptors = quantize(desc, opt.root_sift);
  out.keypoints.resize(kps.size());
  for (size_t i = 0; i < kps.size(); ++i) {
    Keypoint& k = out.keypoints[i];
    k.x = static_cast<float>((kps[i].pt.x + 0.5) * scale - 0.5);
    k.y = static_cast<float>((kps[i].pt.y + 0.5) * scale - 0.5);
    k.scale = static_cast<float>(kps[i].size * scale / 2.0);
    k.orientation = static_cast<float>(kps[i].angle * CV_PI / 180.0);
  }
  return out;
}

void FeatureOptions::check() const {
  requireAtLeast("features.max_features", max_features, 1);
  requireAtLeast("features.max_image_size", max_image_size, 16);
  requirePositive("features.contrast_threshold", contrast_threshold);
  requirePositive("features.edge_threshold", edge_threshold);
}

}  // namespace parallax
