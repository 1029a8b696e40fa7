#include "base/memory_tuning.h"

#include <dirent.h>
#include <fcntl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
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
bool g_huge_pages = true;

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
  if (hi > lo && g_huge_pages) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
}

// Whether this is a virtual machine whose balloon reports free memory to its host (virtio feature
// bit 5, VIRTIO_BALLOON_F_REPORTING). The host then drops the 2 MB free blocks the guest reported,
// and a huge page is built from exactly such a block: its first touch waits for the host to back it
// again, where a 4 KB page still comes from memory the host backs. On this project's machines,
// after any large process has ended (COLMAP in the bench): the temple's features 0.79-1.10 s with
// huge pages, 0.62-0.79 s without; the sceaux castle's run 3.0 s in the kernel, 0.8-0.9 s without.
// Plain reads of sysfs: this runs before the C library's streams are used.
bool hostTakesBackFreeMemory() {
  DIR* dir = opendir("/sys/bus/virtio/drivers/virtio_balloon");
  if (!dir) return false;
  bool reporting = false;
  while (dirent* e = readdir(dir)) {
    if (std::strncmp(e->d_name, "virtio", 6) != 0) continue;
    char path[512];
    std::snprintf(path, sizeof path, "/sys/bus/virtio/drivers/virtio_balloon/%s/features", e->d_name);
    const int fd = open(path, O_RDONLY);
    if (fd < 0) continue;
    char bits[64] = {0};
    const ssize_t n = read(fd, bits, sizeof bits - 1);
    close(fd);
    if (n > 5 && bits[5] == '1') reporting = true;  // one character per feature bit, bit 0 first
  }
  closedir(dir);
  return reporting;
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

bool variableIs(char** env, const char* name, const char* value) {
  const size_t n = std::strlen(name);
  for (char** e = env; e && *e; ++e)
    if (std::strncmp(*e, name, n) == 0 && (*e)[n] == '=') return std::strcmp(*e + n + 1, value) == 0;
  return false;
}

void tuneBeforeLibrariesStart(int, char**, char** env) {
#ifndef PARALLAX_SANITIZED
  if (hasVariable(env, "PARALLAX_DEFAULT_MALLOC")) return;
  mallopt(M_ARENA_MAX, 1);
  if (addressSpaceLimited()) return;
  // PARALLAX_HUGE_PAGES=1 or 0 overrides the choice (benchmarks).
  g_huge_pages = variableIs(env, "PARALLAX_HUGE_PAGES", "1") ||
                 (!variableIs(env, "PARALLAX_HUGE_PAGES", "0") && !hostTakesBackFreeMemory());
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
