#include "base/file_digest.h"

#include <sys/stat.h>

#include <fstream>
#include <vector>

#include <xxhash.h>

#include "base/error.h"
#include "base/hash.h"

namespace parallax {

namespace fs = std::filesystem;

nlohmann::json FileDigest::toJson() const { return {{"size", size}, {"mtime_ns", mtime_ns}, {"xxh3", hash}}; }

FileDigest FileDigest::fromJson(const nlohmann::json& j) {
  FileDigest d;
  if (!j.is_object()) return d;
  d.size = j.value("size", uintmax_t(0));
  d.mtime_ns = j.value("mtime_ns", int64_t(0));
  d.hash = j.value("xxh3", std::string());
  return d;
}

int64_t modificationTimeNs(const fs::path& path) {
  // From stat(), in nanoseconds since 1970 (std::filesystem's clock counts from 2174 in libstdc++:
  // every time in project.json was negative).
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0;
  return static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
}

std::string hashFileContent(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open for reading");
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (in.gcount() > 0) XXH3_64bits_update(state, buf.data(), static_cast<size_t>(in.gcount()));
  }
  const bool failed = in.bad();
  const uint64_t h = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  if (failed) throw Error(path.string(), "read failed");
  return hexHash(h);
}

FileDigest digestFile(const fs::path& path) {
  FileDigest d;
  std::error_code ec;
  d.size = fs::file_size(path, ec);
  if (ec) throw Error(path.string(), "cannot read (" + ec.message() + ")");
  d.mtime_ns = modificationTimeNs(path);
  d.hash = hashFileContent(path);
  return d;
}

std::string fileChangedReason(const fs::path& path, const FileDigest& recorded, bool full) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return path.string() + " has gone";
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) return path.string() + " cannot be read";
  if (size != recorded.size)
    return path.string() + " changed since the stage wrote it (" + std::to_string(size) + " bytes, was " +
           std::to_string(recorded.size) + ")";
  if (!full && modificationTimeNs(path) == recorded.mtime_ns) return "";
  if (recorded.hash.empty()) return "";
  try {
    if (hashFileContent(path) != recorded.hash) return path.string() + " changed since the stage wrote it (content differs)";
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace parallax
