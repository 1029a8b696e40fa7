#pragma once
// What a stage left behind, recorded so a later run can tell whether a file is still the one the
// stage wrote: size and modification time (cheap), and a content hash (XXH3, read only when the
// cheap pair differs, or when `check` asks for it).
#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace parallax {

struct FileDigest {
  uintmax_t size = 0;
  int64_t mtime_ns = 0;
  std::string hash;  // 16 hex digits of XXH3-64 over the content

  nlohmann::json toJson() const;
  static FileDigest fromJson(const nlohmann::json& j);
};

FileDigest digestFile(const std::filesystem::path& path);  // throws Error naming the file
std::string hashFileContent(const std::filesystem::path& path);
int64_t modificationTimeNs(const std::filesystem::path& path);  // since 1970; 0 when unreadable

// Empty when path still holds what `recorded` describes, else why not (in words). full: always
// compare content hashes; otherwise only when size or time differ.
std::string fileChangedReason(const std::filesystem::path& path, const FileDigest& recorded, bool full);

}  // namespace parallax
