#include "matching/pair_selection.h"

#include <cctype>
#include <filesystem>
#include <set>

#include "base/error.h"

namespace parallax {

const char* pairModeName(PairMode mode) {
  switch (mode) {
    case PairMode::Auto: return "auto";
    case PairMode::Exhaustive: return "exhaustive";
    case PairMode::Sequential: return "sequential";
    case PairMode::Retrieval: return "retrieval";
  }
  return "?";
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

std::vector<std::string> sequenceGaps(const std::vector<std::string>& names) {
  struct Numbered { std::string prefix, ext; long long number; int width; };
  std::vector<Numbered> seq;
  for (const auto& n : names) {
    const std::filesystem::path p(n);
    const std::string stem = p.stem().string();
    size_t k = stem.size();
    while (k > 0 && std::isdigit(static_cast<unsigned char>(stem[k - 1]))) --k;
    if (k == stem.size() || stem.size() - k > 12) return {};
    seq.push_back({stem.substr(0, k), p.extension().string(), std::stoll(stem.substr(k)), static_cast<int>(stem.size() - k)});
  }
  auto name = [](const Numbered& f, long long number) {
    std::string digits = std::to_string(number);
    if (static_cast<int>(digits.size()) < f.width) digits.insert(0, f.width - digits.size(), '0');
    return f.prefix + digits + f.ext;
  };
  std::vector<std::string> gaps;
  for (size_t i = 1; i < seq.size(); ++i) {
    const Numbered &a = seq[i - 1], &b = seq[i];
    if (a.prefix != b.prefix || b.number - a.number <= 1) continue;
    const long long missing = b.number - a.number - 1;
    gaps.push_back((missing == 1 ? name(a, a.number + 1) : name(a, a.number + 1) + " .. " + name(a, b.number - 1)) + " missing (" +
                   std::to_string(missing) + " frame" + (missing == 1 ? "" : "s") + "), between " + name(a, a.number) + " and " +
                   name(b, b.number));
  }
  return gaps;
}

}  // namespace parallax
