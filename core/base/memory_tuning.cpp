#include "base/memory_tuning.h"

#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define PARALLAX_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define PARALLAX_SANITIZED 1
#endif

namespace parallax {

namespace {

// Heap reserved ahead, in huge pages: the sceaux castle's features stage peaks at 1.2 GB (two
// photos' SIFT pyramids side by side); with 512 MB reserved the rest came in 4 KB pages (148,000
// faults; 1.5 GB: 2,600 faults, the stage 4.4 -> 3.8 s). M_TOP_PAD is an int: below 2 GB.
constexpr size_t kReserve = size_t(1536) << 20;
constexpr size_t kHugePage = size_t(2) << 20;
bool g_tuned = false;
bool g_release_after_stage = true;

uintptr_t alignUp(uintptr_t v, size_t a) { return (v + a - 1) & ~(uintptr_t(a) - 1); }
uintptr_t alignDown(uintptr_t v, size_t a) { return v & ~(uintptr_t(a) - 1); }

// Grows the heap by kReserve in one step (the allocator's top pad) and marks the new part for huge
// pages. Nothing is touched: the reservation costs address space, not memory.
void reserveHeap() {
  const auto before = reinterpret_cast<uintptr_t>(sbrk(0));
  mallopt(M_TOP_PAD, static_cast<int>(kReserve));
  void* volatile probe = malloc(size_t(1) << 20);  // volatile: the compiler may drop a malloc freed at once
  free(probe);
  mallopt(M_TOP_PAD, 16 << 20);
  const auto after = reinterpret_cast<uintptr_t>(sbrk(0));
  const uintptr_t lo = alignUp(before, kHugePage), hi = alignDown(after, kHugePage);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
}

bool addressSpaceLimited() {
  rlimit r{};
  return getrlimit(RLIMIT_AS, &r) == 0 && r.rlim_cur != RLIM_INFINITY;
}

// The environment as the program was started with it (at this point the C library's own view of
// the environment is not set up yet: getenv finds nothing).
bool hasVariable(char** env, const char* name) {
  const size_t n = std::strlen(name);
  for (char** e = env; e && *e; ++e)
    if (std::strncmp(*e, name, n) == 0 && (*e)[n] == '=') return true;
  return false;
}

void tuneBeforeLibrariesStart(int, char**, char** env) {
#ifndef PARALLAX_SANITIZED
  if (hasVariable(env, "PARALLAX_DEFAULT_MALLOC")) return;
  mallopt(M_ARENA_MAX, 1);
  if (addressSpaceLimited()) return;
  // Every block from the heap, none mapped on its own (glibc maps blocks above its threshold, at
  // most 32 MB, and unmaps them when freed): a pyramid level of a 1800-pixel photo upsampled is
  // 39 MB, and a fresh mapping is zeroed by the kernel on every first touch, for every photo.
  // Without it: sceaux castle features 5.5 -> 4.4 s, 333,000 -> 139,000 page faults. (Where the
  // heap cannot grow, glibc still maps the block instead.) The reserved part of the heap is not
  // handed back when it empties.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(kReserve + (size_t(64) << 20)));
  reserveHeap();
  g_tuned = true;
#endif
}

}  // namespace

// Only an executable's .preinit_array runs; tuneMemoryAllocator() pulls this object into it.
__attribute__((section(".preinit_array"), used)) void (*const kTuneMemoryPreinit)(int, char**, char**) =
    &tuneBeforeLibrariesStart;

bool tuneMemoryAllocator(ProcessLife life) {
  g_release_after_stage = life == ProcessLife::Interactive;
  return g_tuned;
}

void releaseFreeMemory() {
  if (!g_tuned || !g_release_after_stage) return;
  // Everything free goes back (the top of the heap included, which shrinks the reservation), then
  // the reservation is made again: the next stage faults its pages in once more, 2 MB at a time.
  malloc_trim(0);
  reserveHeap();
}

}  // namespace parallax
