#pragma once
// PMVS's patch: a small oriented square on the surface (centre, unit normal) with a reference
// image, the images that should see it (V) and those that also match it photometrically (T).
// PatchPhotometry samples a window x window grid on the patch's plane, one reference pixel apart,
// projects it into the images and scores it by normalised cross-correlation against the reference;
// optimisePatch moves the centre along the reference ray and tilts the normal (three unknowns) by
// Nelder-Mead to maximise the mean correlation.
#include <Eigen/Core>
#include <vector>

#include <opencv2/core.hpp>

#include "mvs/dense_view.h"

namespace parallax {

struct Patch {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, towards the reference camera
  int ref = -1;
  std::vector<int> visible;  // V: images that should see it (not occluded, facing them), ref first
  std::vector<int> good;     // T: the images of V that match it (correlation >= threshold), ref first
  float score = 0;           // mean correlation of T's other images with the reference
};

class PatchPhotometry {
 public:
  // greys: CV_32F in [0, 1], one per view, each the view's size.
  PatchPhotometry(const std::vector<DenseView>& views, const std::vector<cv::Mat>& greys, int window);

  // Correlation of the patch between its reference and image j, in [-1, 1]; -2 when it cannot be
  // measured (outside an image, behind a camera, a flat reference window).
  float correlation(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int ref, int j) const;
  // Correlations with each of `images` (the reference itself is skipped and gets 1).
  std::vector<float> correlations(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int ref, const std::vector<int>& images) const;
  // World length of one pixel of view j at point c.
  double footprint(const Eigen::Vector3d& c, int j) const;
  // The patch lies inside view j (with a margin of half a window) and faces it within max_angle.
  bool facesAndInside(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int j, double cos_max_angle) const;
  const std::vector<DenseView>& views() const { return views_; }
  int window() const { return window_; }

 private:
  // Fills `out` with the window's samples in view j; false when any falls outside.
  bool sample(const Eigen::Vector3d& c, const Eigen::Vector3d& px, const Eigen::Vector3d& py, int j, float* out) const;
  void axes(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int ref, Eigen::Vector3d* px, Eigen::Vector3d* py) const;

  const std::vector<DenseView>& views_;
  const std::vector<cv::Mat>& greys_;
  std::vector<Eigen::Matrix<double, 3, 4>> P_;
  int window_;
};

// Optimises centre (along the reference ray) and normal for the mean correlation with `images`
// (besides the reference). Returns the mean correlation reached; the patch is updated.
float optimisePatch(const PatchPhotometry& photo, Patch& p, const std::vector<int>& images, int max_evaluations = 60);

}  // namespace parallax
