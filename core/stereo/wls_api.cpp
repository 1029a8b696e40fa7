#include "stereo/wls_api.h"

#include "base/module_loader.h"

namespace parallax {

const WlsApi& wlsApi() { return moduleApi<WlsApi>(kWlsModuleName, "parallaxWlsApi", "the disparity filter module", kWlsApiAbi); }

}  // namespace parallax
