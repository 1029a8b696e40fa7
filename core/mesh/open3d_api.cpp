#include "mesh/open3d_api.h"

#include <mutex>

#include "base/error.h"
#include "base/module_loader.h"

namespace parallax {

const Open3dApi& open3dApi() {
  static std::once_flag once;
  static const Open3dApi* api = nullptr;
  static std::string why;
  std::call_once(once, [] {
    try {
      api = static_cast<const Open3dApi*>(openModule(kOpen3dModuleName, "parallaxOpen3dApi", "the meshing module"));
      if (api->abi != kOpen3dApiAbi) {
        api = nullptr;
        why = std::string(kOpen3dModuleName) + ": is from another build of Parallax (its interface differs): reinstall Parallax";
      }
    } catch (const Error& e) {
      why = e.what();
    }
  });
  if (!api) throw Error(why);
  return *api;
}

}  // namespace parallax
