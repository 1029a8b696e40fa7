#pragma once
// Dense fusion of a stereo sequence with known poses (Alcantarilla, Beall, Dellaert: "Large-scale
// dense 3D reconstruction from stereo imagery"). Per keyframe: dense disparity, a 3D point and its
// covariance per pixel; each point is kept when, in the m - 1 neighbouring keyframes, it lands on a
// valid low-uncertainty disparity whose own 3D point is within max_distance (geometric check) and
// its 7x7 windows correlate (mean NCC on zero-mean unit-variance images, photometric check); kept
// points are fused as the uncertainty-weighted mean over the views that agree. Visibility masks stop
// later keyframes from adding what is already there; a radius outlier filter and a voxel grid thin
// each keyframe's points and, at the end, the whole cloud.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "scene/point_cloud.h"
#include "stereo/disparity.h"
#include "stereo/stereo_rig.h"
#include "stereo/stereo_uncertainty.h"

namespace parallax {

struct StereoFusionOptions {
  DisparityOptions disparity;
  StereoErrors errors;
  int neighbourhood = 3;              // m: keyframes compared, the reference in the middle (odd)
  double max_covariance_trace = 0.5;  // T_cov, scene units squared
  double max_distance = 0.5;          // T_dist, scene units
  double min_photo = 0.7;             // T_photo: least mean NCC
  int ncc_window = 7;                 // px, odd
  int min_views = 3;                  // views (the reference included) that must agree
  bool visibility_masks = true;
  double outlier_radius = 0.2;        // scene units (0: no radius filter)
  int outlier_min_neighbours = 3;
  double voxel_size = 0.05;           // scene units (0: no voxel grid)
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct StereoKeyframeReport {
  std::string name;
  long disparity = 0;     // pixels with a valid disparity
  long seen = 0;          // of those, already reconstructed from an earlier keyframe (visibility mask)
  long geometric = 0;     // passed the geometric check
  long photometric = 0;   // passed the photometric check too
  long fused = 0;         // left after the keyframe's radius filter and voxel grid
  double ms_stereo = 0, ms_normalise = 0, ms_multiview = 0, ms_outliers = 0, ms_voxel = 0;
};

struct StereoFusionReport {
  std::vector<StereoKeyframeReport> keyframes;
  size_t points_before_final = 0;  // all keyframes' points, before the final filters
  size_t points = 0;               // the fused cloud
  double ms_final_outliers = 0, ms_final_voxel = 0, seconds = 0;
  StereoKeyframeReport mean() const;  // per keyframe (counts and times)
  nlohmann::json toJson() const;
  std::string table() const;  // the per-step table, as printed by the CLI
};

// Fuses the given keyframes (indices into seq.frames, in order; each must have a pose). Reads the
// photos from seq.left_dir and seq.right_dir; throws Error naming a photo that cannot be read.
PointCloud fuseStereoSequence(const StereoSequence& seq, const std::vector<int>& keyframes, const StereoFusionOptions& options,
                              const Progress& progress, StereoFusionReport& report);

}  // namespace parallax
