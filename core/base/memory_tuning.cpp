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

constexpr size_t kReserve = size_t(512) << 20;     // heap reserved ahead, in huge pages
constexpr size_t kHugePage = size_t(2) << 20;
constexpr size_t kLargestFromHeap = size_t(32) << 20;  // glibc's ceiling; larger blocks are mapped on their own
bool g_tuned = false;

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
  // Fixed thresholds (glibc adapts them otherwise, starting at 128 KB): blocks up to 32 MB come
  // from the heap, and the reserved part of the heap is not handed back when it empties.
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kLargestFromHeap));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(kReserve + (size_t(64) << 20)));
  reserveHeap();
  g_tuned = true;
#endif
}

}  // namespace

// Only an executable's .preinit_array runs; tuneMemoryAllocator() pulls this object into it.
__attribute__((section(".preinit_array"), used)) void (*const kTuneMemoryPreinit)(int, char**, char**) =
    &tuneBeforeLibrariesStart;

bool tuneMemoryAllocator() { return g_tuned; }

void releaseFreeMemory() {
  if (!g_tuned) return;
  // Everything free goes back (the top of the heap included, which shrinks the reservation), then
  // the reservation is made again: the next stage faults its pages in once more, 2 MB at a time.
  malloc_trim(0);
  reserveHeap();
}

}  // namespace parallax
