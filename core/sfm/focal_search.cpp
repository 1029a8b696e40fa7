#include "sfm/focal_search.h"

#include <algorithm>
#include <cmath>

#include "base/log.h"

namespace parallax {

namespace {

constexpr double kSearchBelow = 0.9;  // share of the photos in the first run's largest model
// Where every photo registered but self-calibration could not pin a focal length down and the first
// run's lens is narrow (its focal length at least this many times the long image side: a field of
// view under about 19 degrees, where the shape's depth trades against the focal length), the
// search runs too, up to this many photos (each trial is a whole run).
constexpr double kNarrowLensSides = 3.0;
constexpr int kUnpinnedSearchUpTo = 200;

// A camera's first focal length among those without a prior, or 0 when every camera has one.
int firstUnknownCamera(const std::map<int, Camera>& cameras) {
  for (const auto& [id, cam] : cameras)
    if (!cam.has_prior_focal) return id;
  return 0;
}

FocalTrial describe(const std::vector<Reconstruction>& models, int camera_id, double factor, double start_px) {
  FocalTrial t;
  t.factor = factor;
  t.start_px = start_px;
  if (models.empty()) return t;
  const Reconstruction& best = models.front();
  t.registered = best.numRegistered();
  t.points = best.points.size();
  t.reprojection_px = best.meanReprojectionError();
  if (best.cameras.count(camera_id)) t.final_px = best.cameras.at(camera_id).focalX();
  return t;
}

// More photos registered wins; among equals, more points (by more than 1 %): along a narrow lens's
// or a ring's flat directions a run can settle in a wrong shape (the depth reversed, cameras turned
// tens of degrees) that still reprojects well, but it explains fewer of the matches. Among equals
// again, the lower reprojection error (by more than 2 %, so that the first run, whose start
// self-calibration chose, keeps a tie).
bool better(const FocalTrial& a, const FocalTrial& b) {
  if (a.registered != b.registered) return a.registered > b.registered;
  if (a.points > 1.01 * b.points) return true;
  if (b.points > 1.01 * a.points) return false;
  return a.reprojection_px < 0.98 * b.reprojection_px;
}

}  // namespace

nlohmann::json FocalSearchReport::toJson() const {
  nlohmann::json j = {{"searched", searched}, {"why", why}, {"trials", nlohmann::json::array()}};
  for (const FocalTrial& t : trials)
    j["trials"].push_back({{"factor", t.factor}, {"start_px", t.start_px}, {"final_px", t.final_px},
                           {"registered", t.registered}, {"points", t.points}, {"reprojection_px", t.reprojection_px}});
  if (searched) j["chosen"] = chosen;
  return j;
}

std::vector<double> focalSearchFactors() {
  // 1.2 x 1.5^k from about 0.53 to 9.1: neighbours a factor 1.5 apart, which bundle adjustment
  // bridges from either side.
  std::vector<double> f;
  for (int k = -2; k <= 5; ++k) f.push_back(1.2 * std::pow(1.5, k));
  return f;
}

std::vector<Reconstruction> searchFocalLengths(const MapperInput& input, const MapperOptions& options, std::vector<Reconstruction> first,
                                               const std::map<int, double>& self_calibrated,
                                               const std::function<std::vector<Reconstruction>(IncrementalMapper&, const Progress&)>& run,
                                               const Progress& progress, FocalSearchReport* report) {
  FocalSearchReport& r = *report;
  const int total = static_cast<int>(input.images.size());
  const int camera_id = firstUnknownCamera(input.cameras);
  const double start = camera_id ? input.cameras.at(camera_id).focalX() : 0.0;
  r.trials = {describe(first, camera_id, 0.0, start)};
  r.chosen = 0;
  if (camera_id == 0) {
    r.why = "every camera has a focal length from EXIF or the user";
    return first;
  }
  const std::string registered = "the first run registered " + std::to_string(r.trials[0].registered) + " of " + std::to_string(total) + " photos";
  const bool lost = r.trials[0].registered < kSearchBelow * total;
  const double long_side = std::max(input.cameras.at(camera_id).width, input.cameras.at(camera_id).height);
  const bool narrow = !self_calibrated.count(camera_id) && r.trials[0].final_px >= kNarrowLensSides * long_side;
  // A few photos left out of a large model are the photos' doing, not the lens's, and each trial
  // is a whole run: search where the first run lost a tenth or more, or where a narrow lens's focal
  // length came from the guess alone (a wrong shape registers every photo too).
  if (!lost && !(narrow && total <= kUnpinnedSearchUpTo)) {
    r.why = registered + (narrow ? " through a narrow lens, but a search over more than " + std::to_string(kUnpinnedSearchUpTo) +
                                       " photos would take too long"
                                 : "");
    return first;
  }
  r.searched = true;
  r.why = lost ? registered + " in its largest model and some camera has no focal length from EXIF"
               : registered + " through a narrow lens (focal length " + std::to_string(static_cast<int>(r.trials[0].final_px)) +
                     " px) whose focal length self-calibration could not pin down";
  logInfo("sfm: ", r.why, ": trying focal lengths from 0.5 to 10 times the long image side");
  std::vector<Reconstruction> kept = std::move(first);
  const auto tryFactor = [&](double factor, const Progress& sub) {
    MapperInput trial_input = input;
    for (auto& [id, cam] : trial_input.cameras)
      if (!cam.has_prior_focal) cam.params[0] = factor * std::max(cam.width, cam.height);
    MapperOptions o = options;
    o.self_calibrate = false;
    IncrementalMapper mapper(std::move(trial_input), o);
    std::vector<Reconstruction> models = run(mapper, sub);
    const FocalTrial t = describe(models, camera_id, factor, mapper.input().cameras.at(camera_id).focalX());
    logInfo("sfm: focal length ", t.start_px, " px (", factor, " x the long side): ", t.registered, " / ", total,
            " registered, ", t.points, " points, reprojection error ", t.reprojection_px, " px, focal length after adjustment ",
            t.final_px, " px");
    r.trials.push_back(t);
    if (better(t, r.trials[r.chosen])) {
      r.chosen = r.trials.size() - 1;
      kept = std::move(models);
    }
  };
  // The grid, less the start the first run took; then one more run from the focal length that the
  // best run's adjustment reached: runs that register only part of the photos still agree on it,
  // and a start near it is what a ring or a narrow lens needs.
  std::vector<double> factors;
  for (double f : focalSearchFactors())
    if (std::abs(f * long_side / start - 1.0) > 0.05) factors.push_back(f);
  const double steps = static_cast<double>(factors.size() + 1);
  for (size_t k = 0; k < factors.size(); ++k) {
    progress.check();
    tryFactor(factors[k], progress.sub(k / steps, (k + 1) / steps));
  }
  const double reached = r.trials[r.chosen].final_px;
  if (reached > 0 && r.trials[r.chosen].registered < total) tryFactor(reached / long_side, progress.sub(1.0 - 1.0 / steps, 1.0));
  const FocalTrial& c = r.trials[r.chosen];
  if (r.chosen == 0) logInfo("sfm: kept the first run: no focal length registered more photos");
  else
    logInfo("sfm: kept the run from ", c.start_px, " px: ", c.registered, " / ", total, " registered (the first run ",
            r.trials[0].registered, "), focal length ", c.final_px, " px");
  return kept;
}

}  // namespace parallax
