#pragma once
// Per-view depth and normal maps (row-major; depth 0 = no estimate; normals in the view's camera
// frame, unit length, facing the camera), and their files in COLMAP's binary array format:
// an ASCII header "width&height&channels&" followed by little-endian float32 values, channel-major
// (all of channel 0 row by row, then channel 1, ...), so COLMAP's own tools read them.
#include <filesystem>
#include <vector>

namespace parallax {

struct DepthMap {
  int width = 0, height = 0;
  std::vector<float> depth;  // width * height
  float at(int x, int y) const { return depth[static_cast<size_t>(y) * width + x]; }
  float& at(int x, int y) { return depth[static_cast<size_t>(y) * width + x]; }
};

struct NormalMap {
  int width = 0, height = 0;
  std::vector<float> normal;  // 3 per pixel, interleaved
  const float* at(int x, int y) const { return &normal[3 * (static_cast<size_t>(y) * width + x)]; }
};

// Interleaved (pixel-major) values are written channel-major, as COLMAP stores them. Atomic.
void writeColmapArray(const std::filesystem::path& path, int width, int height, int channels,
                      const std::vector<float>& interleaved);
// Returns interleaved values; throws Error naming the file on a bad header or a short file.
std::vector<float> readColmapArray(const std::filesystem::path& path, int* width, int* height, int* channels);

void writeDepthMap(const std::filesystem::path& path, const DepthMap& d);
DepthMap readDepthMap(const std::filesystem::path& path);
void writeNormalMap(const std::filesystem::path& path, const NormalMap& n);
NormalMap readNormalMap(const std::filesystem::path& path);

}  // namespace parallax
