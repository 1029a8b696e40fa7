// PLY files from other programs (MeshLab, CloudCompare, COLMAP, OpenMVS): as a cloud and as a mesh.
#include "base/error.h"
#include "fuzz_input.h"
#include "io/ply_cloud.h"
#include "io/ply_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace parallax;
  const auto p = fuzz::writeInput("input.ply", data, size);
  try {
    const PointCloud c = readCloudPly(p);
    (void)c.xyz.size();
  } catch (const Error&) {
  }
  try {
    const TriangleMesh m = readMeshPly(p);
    (void)m.faces.size();
  } catch (const Error&) {
  }
  return 0;
}
