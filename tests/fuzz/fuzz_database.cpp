// database.db damaged or made by another program: opened, read through.
#include "base/error.h"
#include "fuzz_input.h"
#include "io/database.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace parallax;
  const auto p = fuzz::writeInput("database.db", data, size);
  for (const char* suffix : {"-wal", "-shm", "-journal"}) std::filesystem::remove(p.string() + suffix);
  (void)Database::integrityProblem(p);
  (void)Database::readStageStamp(p, "features");
  try {
    Database db(p);
    const auto cams = db.readCameras();
    for (const auto& im : db.readImages()) {
      (void)db.readKeypoints(im.image_id);
      (void)db.readDescriptors(im.image_id);
    }
    (void)db.readAllMatches();
    (void)db.readAllTwoViewGeometries();
    (void)cams.size();
  } catch (const Error&) {
  }
  return 0;
}
