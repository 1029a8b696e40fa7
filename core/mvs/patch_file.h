#pragma once
// PMVS's own text format for patches (what PMVS2 writes as models/*.patch), so that tools made for
// PMVS output read ours:
//   PATCHES
//   <count>
//   then per patch: "PATCHS", "x y z 1", "nx ny nz 0", "score 0 0", the number of matching images
//   and their indices, the number of images that only see it and theirs, a blank line.
// Image indices are positions in the dense workspace's image list (dense/sparse/images.txt order).
#include <filesystem>
#include <vector>

#include "mvs/pmvs_patch.h"

namespace parallax {

void writePatchFile(const std::filesystem::path& path, const std::vector<Patch>& patches);  // atomic
// Throws Error naming the file and the line on anything malformed.
std::vector<Patch> readPatchFile(const std::filesystem::path& path);

}  // namespace parallax
