// A COLMAP text model folder (cameras.txt, images.txt, points3D.txt), parts split by "\n====\n".
#include "base/error.h"
#include "fuzz_input.h"
#include "io/model_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace parallax;
  const auto dir = fuzz::scratchDir() / "model";
  std::filesystem::create_directories(dir);
  const auto parts = fuzz::splitParts(data, size, 3);
  fuzz::writeText(dir / "cameras.txt", parts[0]);
  fuzz::writeText(dir / "images.txt", parts[1]);
  fuzz::writeText(dir / "points3D.txt", parts[2]);
  try {
    const Reconstruction r = readColmapText(dir);
    (void)r.images.size();
  } catch (const Error&) {
  }
  return 0;
}
