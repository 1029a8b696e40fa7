#include "widgets/run_estimate.h"

#include <algorithm>

namespace parallax::ui {

double RunEstimate::weight(const std::string& s) {
  // Shares of a typical run on a laptop (fountain-P11, the sample): dense matching dominates.
  if (s == "import") return 1;
  if (s == "features") return 6;
  if (s == "match") return 6;
  if (s == "sfm") return 8;
  if (s == "dense") return 45;
  if (s == "stereo-rig") return 10;
  if (s == "mesh") return 15;
  if (s == "holes") return 3;
  if (s == "texture") return 8;
  if (s == "export") return 5;
  return 5;
}

void RunEstimate::start(const std::vector<std::string>& stages, double now) {
  stages_ = stages;
  total_ = 0;
  for (const auto& s : stages) total_ += weight(s);
  done_ = skipped_ = current_part_ = skipped_time_ = 0;
  started_ = now;
  current_ = 0;
  fraction_ = 0;
  seconds_left_ = -1;
}

void RunEstimate::stageProgress(const std::string& stage, double f, double now) {
  const auto it = std::find(stages_.begin(), stages_.end(), stage);
  if (it != stages_.end()) current_ = int(it - stages_.begin());
  current_part_ = weight(stage) * std::clamp(f, 0.0, 1.0);
  update(now);
}

void RunEstimate::stageDone(const std::string& stage, bool skipped, double now) {
  done_ += weight(stage);
  current_part_ = 0;
  if (skipped) skipped_ += weight(stage);
  update(now);
}

void RunEstimate::update(double now) {
  if (total_ <= 0) return;
  fraction_ = std::max(fraction_, std::min(1.0, (done_ + current_part_) / total_));
  const double worked = done_ - skipped_ + current_part_;
  const double left = total_ - done_ - current_part_;
  const double elapsed = now - started_;
  // Only once a few percent of the real work and two seconds are behind us.
  seconds_left_ = worked > 0.03 * (total_ - skipped_) && elapsed > 2 ? elapsed * left / worked : -1;
}

}  // namespace parallax::ui
