#include "base/progress.h"

#include <algorithm>

#include "base/error.h"

namespace parallax {

void CancelToken::throwIfCancelled() const {
  if (cancelled()) throw Cancelled();
}

void Progress::report(double fraction, const std::string& message) const {
  token_.throwIfCancelled();
  if (!cb_) return;
  fraction = std::clamp(fraction, 0.0, 1.0);
  cb_(begin_ + (end_ - begin_) * fraction, message);
}

Progress Progress::sub(double begin, double end) const {
  Progress p = *this;
  p.begin_ = begin_ + (end_ - begin_) * begin;
  p.end_ = begin_ + (end_ - begin_) * end;
  return p;
}

}  // namespace parallax
