#pragma once
// Stable 64-bit FNV-1a hash, used for stage fingerprints (must not change between runs or builds).
#include <cstdint>
#include <cstdio>
#include <string>

namespace parallax {

inline uint64_t fnv1a(const std::string& s, uint64_t h = 1469598103934665603ULL) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

inline std::string hexHash(uint64_t h) {
  static const char* digits = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) out[i] = digits[h & 15];
  return out;
}

// A number as it enters a fingerprint key: 9 significant digits, the same text on every build.
inline std::string keyNumber(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.9g", v);
  return b;
}

}  // namespace parallax
