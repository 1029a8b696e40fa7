#pragma once
// One progress over a run of several stages, and the time left. Stages weigh what they usually
// cost (dense and mesh most); stages skipped as up to date count as done but not as time spent, so
// the estimate comes from the work actually measured in this run.
#include <string>
#include <vector>

namespace parallax::ui {

class RunEstimate {
 public:
  void start(const std::vector<std::string>& stages, double now_seconds);
  void stageProgress(const std::string& stage, double fraction, double now_seconds);
  void stageDone(const std::string& stage, bool skipped, double now_seconds);
  double fraction() const { return fraction_; }             // 0..1 over the whole run
  double secondsLeft() const { return seconds_left_; }      // < 0 while too little is known
  int stageNumber() const { return current_ + 1; }          // 1-based, of stageCount()
  int stageCount() const { return int(stages_.size()); }
  static double weight(const std::string& stage);

 private:
  void update(double now);
  std::vector<std::string> stages_;
  double total_ = 0, done_ = 0, skipped_ = 0, current_part_ = 0;
  double started_ = 0, skipped_time_ = 0;
  int current_ = 0;
  double fraction_ = 0, seconds_left_ = -1;
};

}  // namespace parallax::ui
