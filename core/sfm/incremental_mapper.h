#pragma once
// Structure from motion. run(): incremental: initial pair from an essential matrix, next-best view
// by visible tracks, robust PnP, multi-view triangulation, local and global bundle adjustment,
// outlier filtering and re-triangulation; new models where the view graph is disconnected.
// runGlobal(): every camera at once: relative poses of the verified pairs, rotation averaging,
// positions from points, then the same triangulation, filtering and adjustments (one model).
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "base/progress.h"
#include "scene/reconstruction.h"
#include "sfm/bundle_adjustment.h"
#include "sfm/correspondence_graph.h"

namespace parallax {

struct MapperOptions {
  double max_reproj_error = 4.0;    // pixels, for triangulation, registration and filtering
  double min_tri_angle_deg = 1.5;  // degrees: points seen under a smaller angle are not triangulated
  double init_tri_angle_deg = 12.0; // preferred median angle of the initial pair
  int init_min_points = 50;         // the initial pair needs this many triangulated points
  int init_candidates = 25;         // initial pairs tried, best first
  int abs_pose_min_inliers = 15;    // a photo registers with this many 2D-3D inliers
  double abs_pose_min_ratio = 0.2;  // that are at least this share of its 2D-3D matches
  int local_ba_images = 6;          // photos adjusted together after each registration
  double global_ba_growth = 1.3;   // run global BA when the model grew by this factor
  bool refine_focal = true;
  // auto: none for narrow fields of view (k1/k2 then trade off against focal length), k1 for
  // moderate, k1+k2 for wide ones; or none | k1 | k1k2.
  std::string refine_distortion = "auto";
  // In the final adjustment only, and kept only when it lowers the reprojection RMS by at least
  // principal_point_min_gain: in a ring of cameras the principal point trades off against tilt.
  bool refine_principal_point = true;
  double principal_point_min_gain = 0.015;
  bool self_calibrate = true;       // estimate focal from F when the camera has no EXIF prior
  bool multiple_models = true;      // photos left over start a model of their own
  int min_model_size = 3;           // photos: smaller models are discarded
  int seed = 1;                     // RANSAC's sampling: the same seed, the same model
  int ba_max_iterations = 100;      // of the final adjustment
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct MapperImage {
  int image_id;
  int camera_id;
  std::string name;
  std::vector<Eigen::Vector2d> points2d;
};

struct MapperInput {
  std::map<int, Camera> cameras;
  std::vector<MapperImage> images;
  CorrespondenceGraph graph;
};

class IncrementalMapper {
 public:
  IncrementalMapper(MapperInput input, MapperOptions options);
  // Models sorted by number of registered images, largest first.
  std::vector<Reconstruction> run(const Progress& progress);
  std::vector<Reconstruction> runGlobal(const Progress& progress);
  // Focal lengths found by self-calibration, per camera (for the summary).
  const std::map<int, double>& selfCalibratedFocals() const { return self_calibrated_; }
  const std::map<std::string, double>& timing() const { return timing_; }
  const MapperInput& input() const { return in_; }  // as given; run() reads it and never changes it

 private:
  Reconstruction emptyModel() const;
  void selfCalibrate();
  bool initialize(Reconstruction& rec, const std::set<int>& taken);
  std::vector<Reconstruction> globalPass(const Progress& progress);
  void logTiming() const;
  bool registerImage(Reconstruction& rec, int image_id);
  int triangulateImage(Reconstruction& rec, int image_id);
  int completeAndMerge(Reconstruction& rec);
  int filterPoints(Reconstruction& rec, const std::set<int64_t>* only);
  void localAdjust(Reconstruction& rec, int image_id);
  // tolerance: Ceres's function tolerance, whole_model_tolerance_ where not given.
  void globalAdjust(Reconstruction& rec, bool final_pass, std::optional<double> tolerance = std::nullopt);
  void finalAdjust(Reconstruction& rec);
  // Registers photos that `excluded` does not name, the best next view first, until none will.
  // done_elsewhere: photos in earlier models, for the progress.
  void growModel(Reconstruction& rec, const std::set<int>& excluded, const Progress& progress, size_t model_number, int done_elsewhere);
  void finishModel(Reconstruction& rec, const Progress& progress);
  // The largest model (models[0]) tries the photos the others took; models all of whose photos
  // joined it are dropped.
  void absorbOtherModels(std::vector<Reconstruction>& models, const Progress& progress);
  // The held model adjusted once more with the principal point free, or a second radial term.
  struct Trial {
    Reconstruction model;
    double error = 0;  // mean reprojection error, px
    bool enough_points = false;  // kept at least 95 % of the held model's points
  };
  Trial trialAdjust(const Reconstruction& held, bool principal_point, bool second_radial_term);
  void distortionMode(const Reconstruction& rec, BundleOptions* bo) const;
  double pixelThresholdToNormalized(const Reconstruction& rec, int image_id, double px) const;
  Eigen::Vector2d normalized(const Reconstruction& rec, int image_id, int idx) const;
  bool goodAngle(const Reconstruction& rec, const std::vector<TrackElement>& track, const Eigen::Vector3d& X) const;

  MapperInput in_;
  MapperOptions opt_;
  // Seconds spent per step, logged at the end (where the time goes).
  std::map<std::string, double> timing_;
  double whole_model_tolerance_ = 1e-6;  // Ceres function tolerance of the whole-model adjustments (see run)
  static constexpr double kNearOptimumTolerance = 1e-4;  // the held pass before the principal point trial
  std::map<int, double> self_calibrated_;
};

}  // namespace parallax
