#include "mvs/depth_map.h"

#include <cstring>
#include <fstream>
#include <string>

#include "base/atomic_file.h"
#include "base/error.h"

namespace parallax {

namespace fs = std::filesystem;

void writeColmapArray(const fs::path& path, int width, int height, int channels, const std::vector<float>& v) {
  const size_t plane = static_cast<size_t>(width) * height;
  if (v.size() != plane * channels) throw Error(path.string(), "array size does not match its dimensions");
  writeFileAtomic(path, [&](std::ostream& os) {
    os << width << "&" << height << "&" << channels << "&";
    std::vector<float> row(width);
    for (int c = 0; c < channels; ++c)
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) row[x] = v[(static_cast<size_t>(y) * width + x) * channels + c];
        os.write(reinterpret_cast<const char*>(row.data()), static_cast<std::streamsize>(row.size() * sizeof(float)));
      }
  });
}

std::vector<float> readColmapArray(const fs::path& path, int* width, int* height, int* channels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open for reading");
  long long dims[3] = {0, 0, 0};
  for (long long& d : dims) {
    std::string field;
    char ch = 0;
    while (in.get(ch) && ch != '&') {
      if (ch < '0' || ch > '9' || field.size() > 9) throw Error(path.string(), "not a COLMAP array (bad header)");
      field += ch;
    }
    if (!in || field.empty()) throw Error(path.string(), "not a COLMAP array (bad header)");
    d = std::stoll(field);
  }
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1 || dims[0] > 65536 || dims[1] > 65536 || dims[2] > 16)
    throw Error(path.string(), "implausible array size in header");
  *width = static_cast<int>(dims[0]);
  *height = static_cast<int>(dims[1]);
  *channels = static_cast<int>(dims[2]);
  const size_t plane = static_cast<size_t>(*width) * *height;
  std::vector<float> planar(plane * *channels);
  if (!in.read(reinterpret_cast<char*>(planar.data()), static_cast<std::streamsize>(planar.size() * sizeof(float))))
    throw Error(path.string(), "truncated array (expected " + std::to_string(planar.size()) + " values)");
  std::vector<float> v(planar.size());
  for (int c = 0; c < *channels; ++c)
    for (size_t i = 0; i < plane; ++i) v[i * *channels + c] = planar[c * plane + i];
  return v;
}

void writeDepthMap(const fs::path& path, const DepthMap& d) { writeColmapArray(path, d.width, d.height, 1, d.depth); }

namespace {
// Reads an array that must have `channels` channels (`what` names it in the error).
std::vector<float> readChannels(const fs::path& path, int channels, const char* what, int* width, int* height) {
  int c = 0;
  std::vector<float> v = readColmapArray(path, width, height, &c);
  if (c != channels)
    throw Error(path.string(), std::string(what) + " has " + std::to_string(channels) + (channels == 1 ? " channel" : " channels") +
                                   ", this file has " + std::to_string(c));
  return v;
}
}  // namespace

DepthMap readDepthMap(const fs::path& path) {
  DepthMap d;
  d.depth = readChannels(path, 1, "a depth map", &d.width, &d.height);
  return d;
}

void writeNormalMap(const fs::path& path, const NormalMap& n) { writeColmapArray(path, n.width, n.height, 3, n.normal); }

NormalMap readNormalMap(const fs::path& path) {
  NormalMap n;
  n.normal = readChannels(path, 3, "a normal map", &n.width, &n.height);
  return n;
}

}  // namespace parallax
