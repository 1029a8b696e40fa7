#pragma once
// Which image pairs to match: all of them, or each image with its next N in name order.
#include <string>
#include <utility>
#include <vector>

namespace parallax {

enum class PairMode { Exhaustive, Sequential };
PairMode pairModeFromName(const std::string& name);

// Indices into a list of n images (ordered by name). Sequential with wrap=true closes a ring.
std::vector<std::pair<int, int>> selectPairs(int n, PairMode mode, int overlap, bool wrap = false);

}  // namespace parallax
