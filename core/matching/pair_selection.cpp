#include "matching/pair_selection.h"

#include <set>

#include "base/error.h"

namespace parallax {

PairMode pairModeFromName(const std::string& name) {
  if (name == "exhaustive") return PairMode::Exhaustive;
  if (name == "sequential") return PairMode::Sequential;
  if (name == "retrieval") return PairMode::Retrieval;
  if (name == "auto") return PairMode::Auto;
  throw Error("match mode '" + name + "'", "unknown (use auto, exhaustive, sequential or retrieval)");
}

std::vector<std::pair<int, int>> selectPairs(int n, PairMode mode, int overlap, bool wrap) {
  std::vector<std::pair<int, int>> pairs;
  if (mode != PairMode::Exhaustive && mode != PairMode::Sequential) throw Error("selectPairs", "retrieval pairs need the descriptors");
  if (mode == PairMode::Exhaustive) {
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) pairs.emplace_back(i, j);
    return pairs;
  }
  std::set<std::pair<int, int>> seen;
  for (int i = 0; i < n; ++i) {
    for (int k = 1; k <= overlap; ++k) {
      int j = i + k;
      if (j >= n) {
        if (!wrap) break;
        j -= n;
      }
      if (j == i) continue;
      auto p = std::make_pair(std::min(i, j), std::max(i, j));
      if (seen.insert(p).second) pairs.push_back(p);
    }
  }
  return pairs;
}

}  // namespace parallax
