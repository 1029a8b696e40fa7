#include "base/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "base/error.h"

namespace parallax {

namespace fs = std::filesystem;

const void* openModule(const std::string& file_name, const char* entry_symbol, const std::string& purpose) {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("PARALLAX_MODULE_DIR"); env && *env) dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path().parent_path() / "lib" / "parallax");
  for (const fs::path& dir : dirs) {
    const fs::path file = dir / file_name;
    if (!fs::exists(file, ec)) continue;
    void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = ::dlerror();
      throw Error(file.string(), std::string("cannot be loaded (") + (e ? e : "unknown reason") + "): reinstall Parallax");
    }
    using Entry = const void* (*)();
    auto entry = reinterpret_cast<Entry>(::dlsym(handle, entry_symbol));
    const void* api = entry ? entry() : nullptr;
    if (!api) throw Error(file.string(), "is not a Parallax module (no " + std::string(entry_symbol) + "): reinstall Parallax");
    return api;  // never closed: the libraries under it keep threads and static state
  }
  std::string where;
  for (const auto& d : dirs) where += " " + d.string();
  throw Error(file_name, purpose + " is missing: not found in" + where + " (reinstall Parallax, or set PARALLAX_MODULE_DIR)");
}

}  // namespace parallax
