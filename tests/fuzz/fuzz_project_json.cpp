// project.json as a hand edit or another version may leave it.
#include "base/error.h"
#include "fuzz_input.h"
#include "project/project.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace parallax;
  const auto dir = fuzz::scratchDir() / "project";
  std::filesystem::create_directories(dir);
  fuzz::writeText(dir / "project.json", std::string(reinterpret_cast<const char*>(data), size));
  try {
    const Project p = Project::open(dir);
    (void)p.toJson().dump();  // what a save would write
    (void)p.usableImages();
  } catch (const Error&) {
  }
  return 0;
}
