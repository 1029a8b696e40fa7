#pragma once
#include <filesystem>

#include "base/progress.h"
#include "scene/reconstruction.h"

namespace parallax {

// Colours each 3D point with the mean of its observations' pixels (bilinear), loading the
// registered images from image_dir in parallel. Unreadable images are skipped with a warning.
void colorizePoints(Reconstruction& rec, const std::filesystem::path& image_dir, const Progress& progress);

}  // namespace parallax
