#include "base/log.h"

#include <atomic>
#include <iostream>
#include <mutex>

namespace parallax {
namespace {
std::mutex g_mutex;
LogSink g_sink;
std::atomic<int> g_level{static_cast<int>(LogLevel::Info)};

const char* levelName(LogLevel l) {
  switch (l) {
    case LogLevel::Debug: return "debug";
    case LogLevel::Info: return "info";
    case LogLevel::Warning: return "warning";
    case LogLevel::Error: return "error";
  }
  return "";
}
}  // namespace

void setLogSink(LogSink sink) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_sink = std::move(sink);
}

void setLogLevel(LogLevel level) { g_level = static_cast<int>(level); }

void logMessage(LogLevel level, const std::string& message) {
  if (static_cast<int>(level) < g_level) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_sink) {
    g_sink(level, message);
    return;
  }
  std::ostream& os = level >= LogLevel::Warning ? std::cerr : std::clog;
  os << "[" << levelName(level) << "] " << message << std::endl;
}

}  // namespace parallax
