#pragma once
// Focal lengths tried when self-calibration cannot be trusted. Photos without an EXIF focal
// length start from a guess that self-calibration refines from the fundamental matrices; for a ring
// of cameras converging on one point, or a narrow lens, those matrices leave the focal length free
// (a flat cost) or point to a wrong one, and then most photos do not register, or all register in
// a wrong shape. Where the largest model leaves out a tenth of the photos or more and some camera
// has no focal prior, or self-calibration could not pin that camera's focal length down, the mapper
// is run again from focal lengths on a log grid (0.5 to 10 times the long image side); the run that
// registers the most photos, with the most points, at the lowest reprojection error, is kept, and
// bundle adjustment has refined its focal length.
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "sfm/incremental_mapper.h"

namespace parallax {

struct FocalTrial {
  double factor = 0;         // starting focal length / long image side (0: the first run's start)
  double start_px = 0;       // of the first camera without a prior
  double final_px = 0;       // after bundle adjustment
  int registered = 0;        // in the largest model
  size_t points = 0;         // of the largest model
  double reprojection_px = 0;
};

struct FocalSearchReport {
  bool searched = false;
  std::string why;           // why the search ran, or why it did not
  std::vector<FocalTrial> trials;  // trials[0]: the first run
  size_t chosen = 0;
  nlohmann::json toJson() const;
};

// The factors of the grid: log-spaced from 0.5 to 10, through the default guess 1.2.
std::vector<double> focalSearchFactors();

// `first` is the mapper's result from `input` as given (models largest first); `self_calibrated`
// the focal lengths its self-calibration found, per camera. Returns the models
// to keep: `first`, or the best trial's. `run` runs a mapper on an input (the incremental or the
// global one); the trials start from each grid focal length with self-calibration off.
std::vector<Reconstruction> searchFocalLengths(const MapperInput& input, const MapperOptions& options, std::vector<Reconstruction> first,
                                               const std::map<int, double>& self_calibrated,
                                               const std::function<std::vector<Reconstruction>(IncrementalMapper&, const Progress&)>& run,
                                               const Progress& progress, FocalSearchReport* report);

}  // namespace parallax
