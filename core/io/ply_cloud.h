#pragma once
// PLY point clouds: written as binary little endian (x y z [nx ny nz] [red green blue], floats and
// uchars, the layout COLMAP's fused.ply uses); read from ASCII or binary files with any extra vertex
// properties (alpha, confidence, ...) and faces ignored. Errors name the file and the problem.
#include <filesystem>

#include "scene/point_cloud.h"

namespace parallax {

void writeCloudPly(const PointCloud& cloud, const std::filesystem::path& path);  // atomic
PointCloud readCloudPly(const std::filesystem::path& path);

}  // namespace parallax
