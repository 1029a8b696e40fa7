#pragma once
// Progress reporting and cooperative cancellation shared by every long stage.
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

namespace parallax {

class CancelToken {
 public:
  void cancel() { flag_->store(true); }
  bool cancelled() const { return flag_->load(); }
  void throwIfCancelled() const;  // throws Cancelled
 private:
  std::shared_ptr<std::atomic<bool>> flag_ = std::make_shared<std::atomic<bool>>(false);
};

using ProgressCallback = std::function<void(double fraction, const std::string& message)>;

// A progress reporter for one stage. Sub-ranges let a stage split its [0,1] into steps.
class Progress {
 public:
  Progress() = default;
  Progress(ProgressCallback cb, CancelToken token) : cb_(std::move(cb)), token_(std::move(token)) {}

  void report(double fraction, const std::string& message) const;
  const CancelToken& token() const { return token_; }
  void check() const { token_.throwIfCancelled(); }
  // A reporter that maps [0,1] onto [begin,end] of this one.
  Progress sub(double begin, double end) const;

 private:
  ProgressCallback cb_;
  CancelToken token_;
  double begin_ = 0.0, end_ = 1.0;
};

}  // namespace parallax
