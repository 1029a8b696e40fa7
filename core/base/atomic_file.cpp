#include "base/atomic_file.h"

#include <fstream>
#include <random>
#include <sstream>
#include <system_error>
#include <unistd.h>

#include "base/error.h"

namespace parallax {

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
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path.string(), "cannot open for writing (is the folder read-only?)");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw;
    }
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error(path.string(), "write failed (disk full?)");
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

}  // namespace parallax
