// Known-camera files: Middlebury *_par.txt, Strecha .camera, robovision HALCON intrinsics and
// extrinsics, known_intrinsics.json, and a KITTI odometry folder (calib.txt + poses.txt). The first
// byte picks the format.
#include "base/error.h"
#include "fuzz_input.h"
#include "io/known_cameras.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace parallax;
  if (size == 0) return 0;
  const int kind = data[0] % 5;
  ++data;
  --size;
  const auto root = fuzz::scratchDir() / ("cams" + std::to_string(kind));
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root);
  try {
    if (kind == 0) {
      fuzz::writeText(root / "temple_par.txt", std::string(reinterpret_cast<const char*>(data), size));
      (void)readKnownCameras(root / "temple_par.txt", "middlebury");
    } else if (kind == 1) {
      fuzz::writeText(root / "0000.png.camera", std::string(reinterpret_cast<const char*>(data), size));
      (void)readKnownCameras(root, "strecha");
    } else if (kind == 2) {
      const auto parts = fuzz::splitParts(data, size, 2);
      fuzz::writeText(root / "intrinsics_camera01.txt", parts[0]);
      fuzz::writeText(root / "extrinsics_camera01.txt", parts[1]);
      fuzz::writeText(root / "camera01.png", "");
      (void)readKnownCameras(root, "robovision");
    } else if (kind == 4) {
      const auto parts = fuzz::splitParts(data, size, 2);
      fuzz::writeText(root / "calib.txt", parts[0]);
      fuzz::writeText(root / "poses.txt", parts[1]);
      (void)readKnownCameras(root, "kitti");
    } else {
      fuzz::writeText(root / "known_intrinsics.json", std::string(reinterpret_cast<const char*>(data), size));
      (void)readKnownIntrinsics(root / "known_intrinsics.json");
    }
  } catch (const Error&) {
  }
  return 0;
}
