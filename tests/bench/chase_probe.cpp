// The virtual machine's state beside each bench round: the time of one step of a pointer chase
// through 4,096 cache lines, each in its own 4 KB page, in random order (one cycle). The lines fit
// the L2 cache but the pages do not fit the TLB, so a step is a cache hit plus a page walk: on this
// project's machines 17 - 20 ns in a normal hour (2026-12-21). In that day's slow spells, when
// Parallax's bundle adjustment slowed by half and the sparse bench's ratio to COLMAP rose by 0.02 -
// 0.03, a chase of the same kind (a random mapping over 128 MB, which falls into a cycle of a few
// thousand lines; 19 ns when this one read 17 - 19) took 29 - 51 ns.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <utility>
#include <vector>

int main() {
  constexpr size_t kLines = 4096, kPage = 4096, kStride = kPage / sizeof(uint32_t);
  std::vector<uint32_t> order(kLines);
  for (uint32_t i = 0; i < kLines; ++i) order[i] = i;
  uint64_t x = 88172645463325252ull;  // xorshift64
  for (size_t i = kLines - 1; i > 0; --i) {  // Sattolo's shuffle: one cycle through every line
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    std::swap(order[i], order[x % i]);
  }
  std::vector<uint32_t> mem(kLines * kStride);  // 16 MB: line k at the start of page k
  for (size_t i = 0; i < kLines; ++i) mem[order[i] * kStride] = order[(i + 1) % kLines] * kStride;
  uint32_t at = 0;
  for (int i = 0; i < 100000; ++i) at = mem[at];  // warm up
  const int steps = 5000000;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) at = mem[at];
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%.1f\n", s / steps * 1e9);
  return at == 0xffffffffu;  // uses the chase's end, so it is not optimised away
}
