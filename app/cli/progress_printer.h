#pragma once
// Progress for the terminal: a redrawn bar when stderr is a TTY, plain lines otherwise.
#include <mutex>
#include <string>

#include "base/progress.h"

namespace parallax::cli {

class ProgressPrinter {
 public:
  explicit ProgressPrinter(std::string stage);
  ~ProgressPrinter();
  void update(double fraction, const std::string& message);
  void finish();
  static void setQuiet(bool quiet);  // -q: no progress output at all

 private:
  std::string stage_;
  bool tty_;
  int last_decile_ = -1;
  bool drawn_ = false;
  std::mutex m_;
};

// The process-wide cancel token, set by SIGINT / SIGTERM.
CancelToken& interruptToken();
void installInterruptHandler();

}  // namespace parallax::cli
