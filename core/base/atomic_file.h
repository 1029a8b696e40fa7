#pragma once
// Artifacts are written to a temporary name beside the target and renamed into place,
// so a crash or cancel never leaves a half-written file that a later run would trust.
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace parallax {

namespace fs = std::filesystem;

// Calls write(stream) on a temp file, flushes, checks for errors, renames to path.
void writeFileAtomic(const fs::path& path, const std::function<void(std::ostream&)>& write);
void writeTextAtomic(const fs::path& path, const std::string& text);
// For writers that need a path (libtiff, SQLite): they write tmp, we rename.
void commitAtomic(const fs::path& tmp, const fs::path& path);
fs::path tempPathFor(const fs::path& path);
// Throws why writing `path` failed, in words, after `context: prefix`: DiskFull with "no space left
// on the disk holding DIR (N KB free)...", else Error (read-only, permission denied, errno's text).
[[noreturn]] void throwWriteFailure(const std::string& context, const fs::path& path, int err, const std::string& prefix = "");
// Throws a clear error when dir cannot be created or written.
void ensureWritableDir(const fs::path& dir);
// Replaces the folder `target` by the fully written folder `staged` (beside it): the old one is
// moved aside, the new one renamed in, the old one removed.
void swapInDirectory(const fs::path& staged, const fs::path& target);
std::string readTextFile(const fs::path& path);
// The JSON in a file; throws Error naming the file: "<what> (<the parser's reason>)".
nlohmann::json readJsonFile(const fs::path& path, const std::string& what);

}  // namespace parallax
