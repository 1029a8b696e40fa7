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
#include <ctime>
#include <string>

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

// Heap reserved ahead, in huge pages: enough for the features stage's peak on the castle's photos
// (two SIFT pyramids side by side); a smaller reservation leaves the rest to 4 KB pages and their
// faults (docs/benchmarks.md, "Memory and page faults"). M_TOP_PAD is an int: below 2 GB.
constexpr size_t kReserve = size_t(1536) << 20;
constexpr size_t kHugePage = size_t(2) << 20;
bool g_tuned = false;
bool g_release_after_stage = true;
bool g_huge_pages = true;
// Why g_huge_pages holds what it does, for the log.
enum class PageChoice { Forced, HostKeepsMemory, Timed } g_page_choice = PageChoice::HostKeepsMemory;
double g_touch_ms[2] = {0, 0};  // where Timed: first touch of 2 MB as a huge page, as small pages

uintptr_t alignUp(uintptr_t v, size_t a) { return (v + a - 1) & ~(uintptr_t(a) - 1); }
uintptr_t alignDown(uintptr_t v, size_t a) { return v & ~(uintptr_t(a) - 1); }

double monotonicSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Writes one byte in every 4 KB page of [p, p + n): the first touch of each page.
void touchPages(uintptr_t p, size_t n) {
  for (size_t off = 0; off < n; off += 4096) *reinterpret_cast<volatile char*>(p + off) = 0;
}

// Whether a huge page's first touch costs less than that of the 512 small pages it replaces,
// timed on two 2 MB pieces of a block from the fresh reservation (memory the run would fault in
// anyway: the block goes back to the heap, touched). Where the host takes back the guest's free
// memory the answer changes from day to day and even within a day, so it is timed at every start
// (hostTakesBackFreeMemory; docs/benchmarks.md, "Memory and page faults").
bool hugePagesPay() {
  // The two pieces from the block's end: its first megabyte held the reservation's probe, whose
  // headers touched a small page there (a huge page cannot be built where one is already).
  constexpr size_t kBlock = 4 * kHugePage;
  void* block = malloc(kBlock);
  if (!block) return false;
  const uintptr_t a = alignDown(reinterpret_cast<uintptr_t>(block) + kBlock, kHugePage) - 2 * kHugePage;
  madvise(reinterpret_cast<void*>(a), kHugePage, MADV_HUGEPAGE);
  madvise(reinterpret_cast<void*>(a + kHugePage), kHugePage, MADV_NOHUGEPAGE);
  const double t0 = monotonicSeconds();
  touchPages(a, kHugePage);
  const double t1 = monotonicSeconds();
  touchPages(a + kHugePage, kHugePage / 2);  // half of it: the small pages' cost is even per page
  const double t2 = monotonicSeconds();
  free(block);
  g_touch_ms[0] = 1e3 * (t1 - t0);
  g_touch_ms[1] = 2e3 * (t2 - t1);
  // Clearly less: where no huge page could be built, both pieces cost the same.
  return g_touch_ms[0] < 0.75 * g_touch_ms[1];
}

// Grows the heap by kReserve in one step (the allocator's top pad) and marks the new part for huge
// or small pages; with `time_pages` (the process's first reservation, where the host takes back
// free memory) the kind is chosen first by hugePagesPay(), and then holds for every reservation.
// Nothing else is touched: the reservation costs address space, not memory.
void reserveHeap(bool time_pages) {
  const auto before = reinterpret_cast<uintptr_t>(sbrk(0));
  mallopt(M_TOP_PAD, static_cast<int>(kReserve));
  // A block larger than all free memory below the top, so that it comes from the top and grows it
  // (after a trim, a smaller one would fit in a free chunk and reserve nothing).
  const struct mallinfo2 info = mallinfo2();
  void* volatile probe = malloc(info.fordblks - info.keepcost + (size_t(1) << 20));  // volatile: the compiler may drop a malloc freed at once
  free(probe);
  mallopt(M_TOP_PAD, 16 << 20);
  const auto after = reinterpret_cast<uintptr_t>(sbrk(0));
  if (time_pages) {
    g_huge_pages = hugePagesPay();
    g_page_choice = PageChoice::Timed;
  }
  // Small pages are asked for too, where the system would otherwise give huge ones unasked
  // (transparent_hugepage/enabled = always).
  const uintptr_t lo = alignUp(before, kHugePage), hi = alignDown(after, kHugePage);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, g_huge_pages ? MADV_HUGEPAGE : MADV_NOHUGEPAGE);
}

// Whether this is a virtual machine whose balloon reports free memory to its host (virtio feature
// bit 5, VIRTIO_BALLOON_F_REPORTING). The host then drops the 2 MB free blocks the guest reported,
// and a huge page is built from exactly such a block: its first touch waits for the host to back it
// again, where a 4 KB page still comes from memory the host backs. Huge pages there may cost or
// pay, from one day to the next, so the choice is timed (hugePagesPay). Plain reads of sysfs: this
// runs before the C library's streams are used.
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
  const bool forced_on = variableIs(env, "PARALLAX_HUGE_PAGES", "1");
  const bool forced_off = variableIs(env, "PARALLAX_HUGE_PAGES", "0");
  g_huge_pages = forced_on || !forced_off;
  if (forced_on || forced_off) g_page_choice = PageChoice::Forced;
  // Every block from the heap, none mapped on its own (glibc maps blocks above its threshold, at
  // most 32 MB, and unmaps them when freed): a pyramid level of a 1800-pixel photo upsampled is
  // 39 MB, and a fresh mapping is zeroed by the kernel on every first touch, for every photo.
  // (Where the heap cannot grow, glibc still maps the block instead.) The reserved part of the heap is not
  // handed back when it empties.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(kReserve + (size_t(64) << 20)));
  reserveHeap(g_page_choice != PageChoice::Forced && hostTakesBackFreeMemory());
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

bool hugePagesInUse() { return g_tuned && g_huge_pages; }

std::string memoryTuningSummary() {
  if (!g_tuned) return "the C library's default allocator";
  std::string s = std::to_string(kReserve >> 20) + " MB of heap reserved, in ";
  s += g_huge_pages ? "huge pages" : "small pages";
  if (g_page_choice == PageChoice::Forced) return s + " (PARALLAX_HUGE_PAGES)";
  if (g_page_choice == PageChoice::HostKeepsMemory) return s + " (the host keeps the guest's free memory)";
  char buf[160];
  std::snprintf(buf, sizeof buf, " (first touch of 2 MB: %.2f ms as a huge page, %.2f ms as small pages)", g_touch_ms[0], g_touch_ms[1]);
  return s + buf;
}

void releaseFreeMemory() {
  if (!g_tuned || !g_release_after_stage) return;
  // Everything free goes back (the top of the heap included, which shrinks the reservation), then
  // the reservation is made again: the next stage faults its pages in once more, 2 MB at a time.
  malloc_trim(0);
  reserveHeap(false);
}

}  // namespace parallax
