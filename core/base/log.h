#pragma once
// Minimal thread-safe logging with a replaceable sink (the GUI routes it into its log dock).
#include <functional>
#include <sstream>
#include <string>

namespace parallax {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

using LogSink = std::function<void(LogLevel, const std::string&)>;

void setLogSink(LogSink sink);
void setLogLevel(LogLevel level);
void logMessage(LogLevel level, const std::string& message);

namespace detail {
inline void append(std::ostringstream&) {}
template <typename T, typename... Rest>
void append(std::ostringstream& os, const T& v, const Rest&... rest) {
  os << v;
  append(os, rest...);
}
}  // namespace detail

template <typename... Args>
void logf(LogLevel level, const Args&... args) {
  std::ostringstream os;
  detail::append(os, args...);
  logMessage(level, os.str());
}
template <typename... Args> void logInfo(const Args&... a) { logf(LogLevel::Info, a...); }
template <typename... Args> void logWarn(const Args&... a) { logf(LogLevel::Warning, a...); }
template <typename... Args> void logError(const Args&... a) { logf(LogLevel::Error, a...); }
template <typename... Args> void logDebug(const Args&... a) { logf(LogLevel::Debug, a...); }

}  // namespace parallax
