#pragma once
// Parts of Parallax that pull in many shared libraries (Open3D for meshing, OpenCV's ximgproc for
// the stereo rig's disparity filter) are modules, opened with dlopen on first use: a linked
// library's dependencies are loaded at every start, and most commands never need these.
#include <mutex>
#include <string>

#include "base/error.h"

namespace parallax {

// Opens <file_name> (looked for in $PARALLAX_MODULE_DIR, then in ../lib/parallax beside the running
// executable: the build tree and the installed layout) and returns what its `entry_symbol`
// function returns (the module's table of functions). The module is never closed. Throws Error
// naming the file and the reason (not found, cannot be loaded, no entry point); `purpose` says in
// words what the module is ("the meshing module").
const void* openModule(const std::string& file_name, const char* entry_symbol, const std::string& purpose);

// A module's table of functions (a struct whose first member is `int abi`), opened once, on first
// use (thread-safe). Throws Error as openModule does, or when the module's abi is not `abi`.
template <typename Api>
const Api& moduleApi(const char* file_name, const char* entry_symbol, const char* purpose, int abi) {
  static std::once_flag once;
  static const Api* api = nullptr;
  static std::string why;
  std::call_once(once, [&] {
    try {
      api = static_cast<const Api*>(openModule(file_name, entry_symbol, purpose));
      if (api->abi != abi) {
        api = nullptr;
        why = std::string(file_name) + ": is from another build of Parallax (its interface differs): reinstall Parallax";
      }
    } catch (const Error& e) {
      why = e.what();
    }
  });
  if (!api) throw Error(why);
  return *api;
}

}  // namespace parallax
