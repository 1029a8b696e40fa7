// Photos as cameras, phones and the internet make them: decoded (EXIF included) by our loader.
#include "base/error.h"
#include "fuzz_input.h"
#include "io/image_codec.h"
#include "io/image_metadata.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace parallax;
  const bool png = size >= 4 && data[1] == 'P' && data[2] == 'N' && data[3] == 'G';
  const auto p = fuzz::writeInput(png ? "photo.png" : "photo.jpg", data, size);
  try {
    const ImageMetadata md = readImageMetadata(p);
    (void)focalPrior(md);
  } catch (const Error&) {
  }
  try {
    (void)decodeImage(data, size, ImageMode::Grey, "photo");  // the grey path (stereo pairs), TIFF too
  } catch (const Error&) {
  }
  return 0;
}
