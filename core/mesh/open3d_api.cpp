#include "mesh/open3d_api.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include "base/error.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> moduleCandidates() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("PARALLAX_MODULE_DIR"); env && *env) dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path().parent_path() / "lib" / "parallax");
  std::vector<fs::path> files;
  for (const auto& d : dirs) files.push_back(d / kOpen3dModuleName);
  return files;
}

const Open3dApi* load(std::string& why) {
  const std::vector<fs::path> candidates = moduleCandidates();
  for (const fs::path& file : candidates) {
    std::error_code ec;
    if (!fs::exists(file, ec)) continue;
    void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = ::dlerror();
      throw Error(file.string(), std::string("cannot be loaded (") + (e ? e : "unknown reason") + "): reinstall Parallax");
    }
    using Entry = const Open3dApi* (*)();
    auto entry = reinterpret_cast<Entry>(::dlsym(handle, "parallaxOpen3dApi"));
    const Open3dApi* api = entry ? entry() : nullptr;
    if (!api || api->abi != kOpen3dApiAbi)
      throw Error(file.string(), "is from another build of Parallax (its interface differs): reinstall Parallax");
    return api;  // never closed: Open3D keeps threads and static state
  }
  why = "not found in";
  for (const auto& f : candidates) why += " " + f.parent_path().string();
  return nullptr;
}

}  // namespace

const Open3dApi& open3dApi() {
  static std::once_flag once;
  static const Open3dApi* api = nullptr;
  static std::string why;
  std::call_once(once, [] {
    try {
      api = load(why);
    } catch (const Error& e) {
      why = e.what();
    }
  });
  if (!api) throw Error(kOpen3dModuleName, "the meshing module is missing: " + why + " (reinstall Parallax, or set PARALLAX_MODULE_DIR)");
  return *api;
}

}  // namespace parallax
