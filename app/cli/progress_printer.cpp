#include "progress_printer.h"

#include <csignal>
#include <cstdio>
#include <unistd.h>

#include "base/log.h"

namespace parallax::cli {

namespace {
bool g_quiet = false;
}

void ProgressPrinter::setQuiet(bool quiet) { g_quiet = quiet; }

ProgressPrinter::ProgressPrinter(std::string stage) : stage_(std::move(stage)), tty_(::isatty(2) != 0) {}
ProgressPrinter::~ProgressPrinter() { finish(); }

void ProgressPrinter::update(double fraction, const std::string& message) {
  if (g_quiet) return;
  std::lock_guard<std::mutex> lock(m_);
  const int pct = static_cast<int>(fraction * 100 + 0.5);
  if (tty_) {
    const int width = 30, filled = static_cast<int>(fraction * width + 0.5);
    std::string bar(filled, '#');
    bar.resize(width, ' ');
    std::string msg = message.substr(0, 60);
    std::fprintf(stderr, "\r%-9s [%s] %3d%% %-60s", stage_.c_str(), bar.c_str(), pct, msg.c_str());
    std::fflush(stderr);
    drawn_ = true;
    return;
  }
  const int decile = pct / 10;
  if (decile != last_decile_) {
    last_decile_ = decile;
    std::fprintf(stderr, "%s: %d%% %s\n", stage_.c_str(), pct, message.c_str());
  }
}

void ProgressPrinter::finish() {
  std::lock_guard<std::mutex> lock(m_);
  if (tty_ && drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

CancelToken& interruptToken() {
  static CancelToken token;
  return token;
}

namespace {
CancelToken* g_token = nullptr;
extern "C" void onSignal(int) {
  if (g_token) g_token->cancel();
}
}  // namespace

void installInterruptHandler() {
  g_token = &interruptToken();
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
}

}  // namespace parallax::cli
