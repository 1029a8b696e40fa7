#include "base/atomic_file.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <system_error>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "base/error.h"

namespace parallax {

void throwWriteFailure(const std::string& context, const fs::path& path, int err, const std::string& prefix) {
  struct statvfs vfs {};
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (::statvfs(dir.c_str(), &vfs) == 0) {
    const double free_bytes = static_cast<double>(vfs.f_bavail) * vfs.f_frsize;
    if (err == ENOSPC || free_bytes < 1 << 20 || (vfs.f_favail == 0 && vfs.f_files > 0))
      throw DiskFull(context, prefix + "no space left on the disk holding " + dir.string() + " (" +
                                  std::to_string(static_cast<long long>(free_bytes / 1024)) + " KB free): free some space and run again");
    if (vfs.f_flag & ST_RDONLY) throw Error(context, prefix + "the disk holding " + dir.string() + " is read-only");
  }
  if (err == EACCES || err == EPERM) throw Error(context, prefix + "permission denied (is the folder read-only?)");
  throw Error(context, prefix + (err ? std::string("write failed (") + std::strerror(err) + ")" : "write failed"));
}

fs::path tempPathFor(const fs::path& path) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  std::ostringstream name;
  name << "." << path.filename().string() << ".tmp-" << ::getpid() << "-" << std::hex << (rng() & 0xffffff);
  return path.parent_path() / name.str();
}

void commitAtomic(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path.string(), "cannot move the finished file into place (" + ec.message() + ")");
  }
}

void writeFileAtomic(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  if (!path.parent_path().empty()) ensureWritableDir(path.parent_path());
  const fs::path tmp = tempPathFor(path);
  {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throwWriteFailure(path.string(), path, errno, "cannot open for writing: ");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw;
    }
    errno = 0;
    out.flush();
    const int flush_err = errno;
    out.close();  // the last buffered bytes reach the disk here, or fail here
    if (!out) {
      const int err = flush_err ? flush_err : errno;
      std::error_code ec;
      fs::remove(tmp, ec);
      throwWriteFailure(path.string(), path, err);
    }
  }
  commitAtomic(tmp, path);
}

void writeTextAtomic(const fs::path& path, const std::string& text) {
  writeFileAtomic(path, [&](std::ostream& os) { os << text; });
}

void ensureWritableDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec && !fs::is_directory(dir)) throw Error(dir.string(), "cannot create folder (" + ec.message() + ")");
  if (::access(dir.c_str(), W_OK) != 0) throw Error(dir.string(), "folder is not writable");
}

void swapInDirectory(const fs::path& staged, const fs::path& target) {
  const fs::path old = target.parent_path() / ("." + target.filename().string() + ".old");
  std::error_code ec;
  fs::remove_all(old, ec);
  if (fs::exists(target)) fs::rename(target, old);
  fs::rename(staged, target);
  fs::remove_all(old, ec);
}

std::string readTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json readJsonFile(const fs::path& path, const std::string& what) {
  const std::string text = readTextFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string(), what + " (" + e.what() + ")");
  }
}

}  // namespace parallax
