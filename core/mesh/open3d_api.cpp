#include "mesh/open3d_api.h"

#include "base/module_loader.h"

namespace parallax {

const Open3dApi& open3dApi() { return moduleApi<Open3dApi>(kOpen3dModuleName, "parallaxOpen3dApi", "the meshing module", kOpen3dApiAbi); }

}  // namespace parallax
