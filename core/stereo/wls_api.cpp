#include "stereo/wls_api.h"

#include <mutex>

#include "base/error.h"
#include "base/module_loader.h"

namespace parallax {

const WlsApi& wlsApi() {
  static std::once_flag once;
  static const WlsApi* api = nullptr;
  static std::string why;
  std::call_once(once, [] {
    try {
      api = static_cast<const WlsApi*>(openModule(kWlsModuleName, "parallaxWlsApi", "the disparity filter module"));
      if (api->abi != kWlsApiAbi) {
        api = nullptr;
        why = std::string(kWlsModuleName) + ": is from another build of Parallax (its interface differs): reinstall Parallax";
      }
    } catch (const Error& e) {
      why = e.what();
    }
  });
  if (!api) throw Error(why);
  return *api;
}

}  // namespace parallax
