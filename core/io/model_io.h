#pragma once
// Writing and reading sparse models: COLMAP text (cameras.txt, images.txt, points3D.txt),
// coloured PLY, Bundler bundle.out (+ list.txt) and VisualSfM NVM.
#include <filesystem>

#include "scene/reconstruction.h"

namespace parallax {

void writeColmapText(const Reconstruction& rec, const std::filesystem::path& dir);
Reconstruction readColmapText(const std::filesystem::path& dir);  // throws Error naming the file/line
void writePointsPly(const Reconstruction& rec, const std::filesystem::path& path);
void writeBundler(const Reconstruction& rec, const std::filesystem::path& bundle_out, const std::filesystem::path& list_txt);
void writeNvm(const Reconstruction& rec, const std::filesystem::path& path);

}  // namespace parallax
