// Descriptor matching with 8-bit dot products (AVX-512 VNNI), chosen at run time: the stored
// descriptors are bytes, so their dot products are exact in 32-bit integers, and one VNNI
// instruction does 64 byte multiply-adds where a float FMA does 16. On sceaux's 8000-feature photos
// the float GEMM was two thirds of the match stage.
//
// vpdpbusd multiplies unsigned bytes by signed bytes: the second image's bytes are stored shifted by
// -128 (b' = b - 128), and a.b = a.b' + 128 * sum(a), exactly.
// GCC 12 warns inside its own AVX-512 intrinsics (_mm512_undefined_ps as the unused merge source).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <vector>

#include "matching/descriptor_matcher.h"

namespace parallax {

namespace {

constexpr int kDims = 128;
constexpr int kGroups = kDims / 4;  // 4 bytes per 32-bit lane
constexpr int kRowBlock = 8;        // rows of one kernel step (the rows are padded to a multiple)
constexpr int kTileRows = 128;      // rows x columns of scores computed, then scanned, while in L2
constexpr int kTileCols = 1024;     // a multiple of 32 (two 16-column blocks per kernel step)

struct Prepared {
  std::vector<uint8_t> a;         // rows padded to a multiple of kRowBlock (zero rows), 128 bytes each
  std::vector<float> ia;          // 1 / |a_i| (0 for zero rows)
  std::vector<int32_t> a_shift;   // 128 * sum(a_i)
  std::vector<int8_t> b;          // 16-column blocks: [block][group][column][4 bytes], shifted by -128
  std::vector<float> ib;          // 1 / |b_j| (0 for padding)
  int na = 0, nb = 0, nap = 0, nbp = 0;
};

int64_t byteDot(const uint8_t* a, const uint8_t* b) {
  int64_t s = 0;
  for (int k = 0; k < kDims; ++k) s += int(a[k]) * int(b[k]);
  return s;
}

float inverseNorm(const uint8_t* d) {
  const int64_t s = byteDot(d, d);
  return s > 0 ? static_cast<float>(1.0 / std::sqrt(static_cast<double>(s))) : 0.0f;
}

void prepare(const cv::Mat& a, const cv::Mat& b, Prepared& p) {
  p.na = a.rows;
  p.nb = b.rows;
  p.nap = (p.na + kRowBlock - 1) / kRowBlock * kRowBlock;
  p.nbp = (p.nb + 31) / 32 * 32;
  p.a.assign(static_cast<size_t>(p.nap) * kDims, 0);
  p.ia.assign(p.nap, 0.0f);
  p.a_shift.assign(p.nap, 0);
  for (int i = 0; i < p.na; ++i) {
    const uint8_t* d = a.ptr<uint8_t>(i);
    std::memcpy(&p.a[static_cast<size_t>(i) * kDims], d, kDims);
    int32_t s = 0;
    for (int k = 0; k < kDims; ++k) s += d[k];
    p.a_shift[i] = 128 * s;
    p.ia[i] = inverseNorm(d);
  }
  p.b.assign(static_cast<size_t>(p.nbp) * kDims, static_cast<int8_t>(-128));  // padding: b = 0
  p.ib.assign(p.nbp, 0.0f);
  for (int j = 0; j < p.nb; ++j) {
    const uint8_t* d = b.ptr<uint8_t>(j);
    int8_t* block = &p.b[static_cast<size_t>(j / 16) * 16 * kDims];
    const int col = j % 16;
    for (int g = 0; g < kGroups; ++g)
      for (int t = 0; t < 4; ++t) block[(g * 16 + col) * 4 + t] = static_cast<int8_t>(int(d[g * 4 + t]) - 128);
    p.ib[j] = inverseNorm(d);
  }
}

// acc += the dot products of four unsigned bytes of a with four signed bytes of b, per 32-bit lane
// (vpdpbusd). Written as assembly, and scoreTile kept out of line: with the intrinsic GCC 12 copies
// each of the sixteen accumulators to a scratch register and back around every instruction and
// keeps two of them on the stack (a store and a load in those two dependency chains); with the
// assembly inlined into scoreTile's caller it keeps all sixteen there.
__attribute__((target("avx512f,avx512bw,avx512vnni"))) inline void dotBytes(__m512i& acc, __m512i a, __m512i b) {
  asm("vpdpbusd %2, %1, %0" : "+v"(acc) : "v"(a), "v"(b));
}

// scores[r][c] = (a_r . b_c) / |b_c| for rows [r0, r0 + rows) (a multiple of kRowBlock) and
// columns [c0, c0 + cols) (a multiple of 32), row stride kTileCols; col_best[c0 + c] raised to the
// full scores (a_r . b_c) / (|a_r| |b_c|) of these rows. Eight rows by 32 columns at a
// time: 16 accumulators hide the dot-product latency where two VNNI units issue each cycle
// (docs/benchmarks.md, "8-bit descriptor scores").
__attribute__((target("avx512f,avx512bw,avx512vnni"), noinline)) void scoreTile(const Prepared& p, int r0, int rows, int c0, int cols,
                                                                    float* scores, float* col_best) {
  for (int r = 0; r < rows; r += kRowBlock) {
    const uint8_t* a0 = &p.a[static_cast<size_t>(r0 + r) * kDims];
    __m512i sh[kRowBlock];
    for (int k = 0; k < kRowBlock; ++k) sh[k] = _mm512_set1_epi32(p.a_shift[r0 + r + k]);
    for (int c = 0; c < cols; c += 32) {
      const int8_t* b0 = &p.b[static_cast<size_t>(c0 + c) * kDims];
      const int8_t* b1 = b0 + 16 * kDims;
      __m512i s0[kRowBlock], s1[kRowBlock];
      for (int k = 0; k < kRowBlock; ++k) s0[k] = s1[k] = sh[k];
      for (int g = 0; g < kGroups; ++g) {
        const __m512i v0 = _mm512_loadu_si512(b0 + g * 64), v1 = _mm512_loadu_si512(b1 + g * 64);
        for (int k = 0; k < kRowBlock; ++k) {
          int32_t w;
          std::memcpy(&w, a0 + k * kDims + g * 4, 4);
          const __m512i x = _mm512_set1_epi32(w);
          dotBytes(s0[k], x, v0);
          dotBytes(s1[k], x, v1);
        }
      }
      const __m512 ib0 = _mm512_loadu_ps(&p.ib[c0 + c]), ib1 = _mm512_loadu_ps(&p.ib[c0 + c + 16]);
      float* out = scores + static_cast<size_t>(r) * kTileCols + c;
      float* cb = col_best + c0 + c;
      __m512 m0 = _mm512_loadu_ps(cb), m1 = _mm512_loadu_ps(cb + 16);
      for (int k = 0; k < kRowBlock; ++k) {
        const __m512 f0 = _mm512_mul_ps(_mm512_cvtepi32_ps(s0[k]), ib0), f1 = _mm512_mul_ps(_mm512_cvtepi32_ps(s1[k]), ib1);
        _mm512_storeu_ps(out + k * kTileCols, f0);
        _mm512_storeu_ps(out + k * kTileCols + 16, f1);
        // The columns' maxima of the full score, eight rows at once. A padding row (zero bytes,
        // 1 / |a| = 0) gives 0, which changes no maximum: real scores of byte descriptors are >= 0.
        const __m512 ia = _mm512_set1_ps(p.ia[r0 + r + k]);
        m0 = _mm512_max_ps(m0, _mm512_mul_ps(f0, ia));
        m1 = _mm512_max_ps(m1, _mm512_mul_ps(f1, ia));
      }
      _mm512_storeu_ps(cb, m0);
      _mm512_storeu_ps(cb + 16, m1);
    }
  }
}

// Best so far of one row: the top two scores (in units of |a_i|) and the best one's column.
struct RowBest {
  float best = -2.0f, second = -2.0f;
  int col = -1;
};

// The lanes of a 16-float step that lie within a row with `left` columns still to go.
inline __mmask16 lanesLeft(int left) {
  return left >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << left) - 1);
}

// best, second: each lane's two largest values so far, with v's lanes added. (A function of its
// own: a lambda does not inherit its enclosing function's target attribute, so a generic build
// could not inline the AVX-512 intrinsics into one.)
__attribute__((target("avx512f,avx512bw,avx512vnni"))) inline void addToBestTwo(__m512& best, __m512& second, __m512 v) {
  second = _mm512_max_ps(second, _mm512_min_ps(best, v));
  best = _mm512_max_ps(best, v);
}

// One pass over a tile's row for the best and second score per lane (the columns' maxima are
// scoreTile's), then the best one's column found by a search from the left, which stops at the
// first column holding it (ties keep the lower column, as the float path does); merged into the
// row's best of the earlier tiles.
__attribute__((target("avx512f,avx512bw,avx512vnni"))) void scanTileRow(const float* row, int c0, int cols, RowBest& rb) {
  // Four independent (best, second) pairs per lane: one pair's two dependency chains would hold
  // the loop to a max instruction's latency per 16 columns.
  constexpr int kChains = 4;
  __m512 l1[kChains], l2[kChains];
  for (int q = 0; q < kChains; ++q) l1[q] = l2[q] = _mm512_set1_ps(-2.0f);
  const int full = cols & ~(16 * kChains - 1);
  for (int c = 0; c < full; c += 16 * kChains)
    for (int q = 0; q < kChains; ++q) addToBestTwo(l1[q], l2[q], _mm512_loadu_ps(row + c + 16 * q));
  for (int c = full; c < cols; c += 16)
    addToBestTwo(l1[0], l2[0], _mm512_mask_loadu_ps(_mm512_set1_ps(-2.0f), lanesLeft(cols - c), row + c));
  for (int q = 1; q < kChains; ++q) {  // merged: the second of two pairs is the larger of their seconds and the smaller best
    l2[0] = _mm512_max_ps(_mm512_max_ps(l2[0], l2[q]), _mm512_min_ps(l1[0], l1[q]));
    l1[0] = _mm512_max_ps(l1[0], l1[q]);
  }
  alignas(64) float b1[16], b2[16];
  _mm512_store_ps(b1, l1[0]);
  _mm512_store_ps(b2, l2[0]);
  int win = 0;
  for (int l = 1; l < 16; ++l)
    if (b1[l] > b1[win]) win = l;
  const float best = b1[win];
  float s2 = b2[win];
  for (int l = 0; l < 16; ++l)
    if (l != win) s2 = std::max(s2, b1[l]);
  if (best > rb.best) {
    const __m512 bv = _mm512_set1_ps(best);
    int col = -1;
    for (int c = 0; col < 0; c += 16) {  // the row holds `best`: the search ends within it
      const __mmask16 eq = _mm512_mask_cmp_ps_mask(lanesLeft(cols - c), _mm512_loadu_ps(row + c), bv, _CMP_EQ_OQ);
      if (eq) col = c + __builtin_ctz(eq);
    }
    rb.second = std::max(rb.best, s2);
    rb.best = best;
    rb.col = c0 + col;
  } else {
    rb.second = std::max(rb.second, best);
  }
}

}  // namespace

bool byteMatchingAvailable() {
  // PARALLAX_FLOAT_MATCHING=1 takes the float path here too (benchmarks; the path other CPUs take).
  static const bool ok = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                         __builtin_cpu_supports("avx512vnni") && !std::getenv("PARALLAX_FLOAT_MATCHING");
  return ok;
}

std::vector<FeatureMatch> matchDescriptorBytesVnni(const cv::Mat& a, const cv::Mat& b, const MatchOptions& opt) {
  if (a.rows < 2 || b.rows < 2) return {};
  thread_local Prepared p;
  thread_local std::vector<float> tile;
  prepare(a, b, p);
  tile.resize(static_cast<size_t>(kTileRows) * kTileCols);
  std::vector<float> col_best(p.nbp, -2.0f);  // best score of each column over all rows
  std::vector<RowBest> rows(p.na);
  for (int r0 = 0; r0 < p.nap; r0 += kTileRows) {
    const int nr = std::min(kTileRows, p.nap - r0);
    for (int c0 = 0; c0 < p.nbp; c0 += kTileCols) {
      const int nc = std::min(kTileCols, p.nbp - c0);
      scoreTile(p, r0, nr, c0, nc, tile.data(), col_best.data());
      const int real_cols = std::min(nc, p.nb - c0);
      for (int r = 0; r < nr && r0 + r < p.na; ++r)
        scanTileRow(tile.data() + static_cast<size_t>(r) * kTileCols, c0, real_cols, rows[r0 + r]);
    }
  }
  // The same tests as the float path (descriptor_matcher.cpp), on the same scores.
  const float min_dot = static_cast<float>(1.0 - 0.5 * opt.max_distance * opt.max_distance);
  const float ratio2 = static_cast<float>(opt.ratio * opt.ratio);
  std::vector<char> row_ok(p.na, 0);
  for (int i = 0; i < p.na; ++i) {
    const float s1 = rows[i].best * p.ia[i], s2 = rows[i].second * p.ia[i];
    const float d1 = std::max(0.0f, 2 - 2 * s1), d2 = std::max(0.0f, 2 - 2 * s2);
    row_ok[i] = (rows[i].col >= 0 && s1 >= min_dot && d1 <= ratio2 * d2) ? 1 : 0;
  }
  std::vector<int> best_col(p.na);
  for (int i = 0; i < p.na; ++i) best_col[i] = rows[i].col;
  // The score computed as the scan did: exact integer dot, then the same two products.
  return crossCheckedMatches(row_ok, best_col, col_best, [&](int i, int j) {
    const int32_t dot = static_cast<int32_t>(byteDot(a.ptr<uint8_t>(i), b.ptr<uint8_t>(j)));
    return static_cast<float>(dot) * p.ib[j] * p.ia[i];
  }, opt.cross_check);
}

}  // namespace parallax
