#include "tasks/task_record.h"

#include <fstream>

#include "base/atomic_file.h"

namespace parallax {

namespace fs = std::filesystem;

bool taskDone(const fs::path& record, const std::string& fingerprint) {
  std::ifstream in(record);
  std::string line;
  return in && std::getline(in, line) && line == fingerprint;
}

void markTaskDone(const fs::path& record, const std::string& fingerprint) { writeTextAtomic(record, fingerprint + "\n"); }

std::string fileStamp(const fs::path& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return "missing";
  const auto time = fs::last_write_time(path, ec);
  return std::to_string(size) + ":" + std::to_string(time.time_since_epoch().count());
}

}  // namespace parallax
