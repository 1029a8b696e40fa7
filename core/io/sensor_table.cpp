// Sensor widths (mm) of common cameras, for turning an EXIF focal length in mm into pixels when the
// 35 mm equivalent is missing. Matching is by case-insensitive substring of "make model".
#include <algorithm>
#include <cctype>
#include <string>

#include "io/image_metadata.h"

namespace parallax {
namespace {
struct SensorEntry {
  const char* key;
  double width_mm;
};
// Longer, more specific keys first.
const SensorEntry kSensors[] = {
    {"kodak easyshare z650", 5.75}, {"kodak z650", 5.75}, {"kodak", 5.75},
    {"canon eos 5d", 35.8}, {"canon eos 6d", 35.8}, {"canon eos r5", 36.0}, {"canon eos r6", 35.9},
    {"canon eos 7d", 22.3}, {"canon eos 80d", 22.5}, {"canon eos 90d", 22.3}, {"canon eos rebel", 22.3},
    {"canon eos 600d", 22.3}, {"canon eos 700d", 22.3}, {"canon eos 750d", 22.3}, {"canon eos 2000d", 22.3},
    {"canon eos d60", 22.7}, {"canon eos", 22.3}, {"canon powershot g", 7.44}, {"canon powershot s", 7.44},
    {"canon powershot", 6.17}, {"canon ixus", 6.17},
    {"nikon d850", 35.9}, {"nikon d810", 35.9}, {"nikon d800", 35.9}, {"nikon d750", 35.9}, {"nikon d610", 35.9},
    {"nikon d700", 36.0}, {"nikon z 6", 35.9}, {"nikon z 7", 35.9}, {"nikon d7", 23.5}, {"nikon d5", 23.5},
    {"nikon d3", 23.5}, {"nikon d90", 23.6}, {"nikon coolpix", 6.17}, {"nikon", 23.5},
    {"sony ilce-7", 35.8}, {"sony ilce-6", 23.5}, {"sony ilce", 23.5}, {"sony dsc-rx100", 13.2},
    {"sony dsc", 6.17}, {"sony nex", 23.4},
    {"fujifilm x-t", 23.5}, {"fujifilm x-e", 23.5}, {"fujifilm x100", 23.5}, {"fujifilm", 23.5},
    {"olympus", 17.3}, {"panasonic dmc-gh", 17.3}, {"panasonic dmc-g", 17.3}, {"panasonic dmc-fz", 6.17},
    {"panasonic", 17.3}, {"pentax k", 23.5}, {"samsung sm-", 5.6}, {"samsung", 6.17},
    {"apple iphone", 4.8}, {"google pixel", 6.17}, {"huawei", 5.6}, {"xiaomi", 5.6},
    {"gopro", 6.17}, {"dji fc", 6.3}, {"dji", 13.2}, {"ricoh gr", 23.7}, {"leica m", 35.8},
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}
}  // namespace

double sensorWidthMM(const std::string& make, const std::string& model) {
  std::string m = lower(model);
  std::string mk = lower(make);
  // Many cameras repeat the make inside the model ("Canon EOS 5D"); avoid "canon canon eos".
  const std::string full = (m.rfind(mk, 0) == 0 || mk.empty()) ? m : mk + " " + m;
  for (const auto& e : kSensors)
    if (full.find(e.key) != std::string::npos) return e.width_mm;
  return 0;
}

}  // namespace parallax
