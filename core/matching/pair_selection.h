#pragma once
// Which image pairs to match: all of them, or each image with its next N in name order (retrieval,
// the third way, lives in image_retrieval.h; auto picks exhaustive or retrieval by collection size).
#include <string>
#include <utility>
#include <vector>

namespace parallax {

enum class PairMode { Auto, Exhaustive, Sequential, Retrieval };
const char* pairModeName(PairMode mode);

// Indices into a list of n images (ordered by name), for Exhaustive and Sequential. Sequential with
// wrap=true closes a ring.
std::vector<std::pair<int, int>> selectPairs(int n, PairMode mode, int overlap, bool wrap = false);

// Where a numbered sequence (names ending in a frame number: 000012.png, view_012.png) skips
// frames: one line per gap ("000010.png .. 000014.png missing, between 000009.png and 000015.png").
// Empty when the names are not all numbered or nothing is missing. names: in name order.
std::vector<std::string> sequenceGaps(const std::vector<std::string>& names);

}  // namespace parallax
