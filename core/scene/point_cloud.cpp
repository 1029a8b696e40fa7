#include "scene/point_cloud.h"

namespace parallax {

void PointCloud::reserve(size_t n) {
  xyz.reserve(n);
  normal.reserve(n);
  rgb.reserve(n);
}

void PointCloud::filter(const std::vector<bool>& keep) {
  size_t j = 0;
  for (size_t i = 0; i < xyz.size(); ++i) {
    if (!keep[i]) continue;
    xyz[j] = xyz[i];
    if (hasNormals()) normal[j] = normal[i];
    if (hasColors()) rgb[j] = rgb[i];
    ++j;
  }
  xyz.resize(j);
  if (hasNormals()) normal.resize(j);
  if (hasColors()) rgb.resize(j);
}

}  // namespace parallax
