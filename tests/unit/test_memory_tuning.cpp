// The allocator's tuning (base/memory_tuning.h): the heap's blocks come in the pages it chose.
#include <gtest/gtest.h>

#include <malloc.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include "base/atomic_file.h"
#include "base/memory_tuning.h"

using namespace parallax;
namespace fs = std::filesystem;

namespace {

// This process's anonymous memory in transparent huge pages, in kB.
long anonHugeKb() {
  std::istringstream in(readTextFile("/proc/self/smaps_rollup"));
  const std::string key = "AnonHugePages:";
  for (std::string line; std::getline(in, line);)
    if (line.compare(0, key.size(), key) == 0) return std::atol(line.c_str() + key.size());
  return 0;
}

}  // namespace

TEST(MemoryTuning, HeapBlocksComeInTheChosenPages) {
  if (!tuneMemoryAllocator(ProcessLife::Interactive))
    GTEST_SKIP() << "the allocator tuning is off here (sanitizer, ulimit -v or PARALLAX_DEFAULT_MALLOC)";
  const fs::path thp_setting = "/sys/kernel/mm/transparent_hugepage/enabled";
  const std::string thp = fs::exists(thp_setting) ? readTextFile(thp_setting) : "";
  const bool possible = !thp.empty() && thp.find("[never]") == std::string::npos;
  EXPECT_NE(memoryTuningSummary().find(hugePagesInUse() ? "in huge pages" : "in small pages"), std::string::npos)
      << memoryTuningSummary();
  // Fresh pages: the heap's top reserved again, and a block larger than all its other free memory
  // (what earlier tests freed was touched already, in whatever pages it had) taken from that top;
  // only the block's last 64 MB are used.
  releaseFreeMemory();
  constexpr size_t kUsed = size_t(64) << 20;
  const struct mallinfo2 info = mallinfo2();
  const size_t request = info.fordblks - info.keepcost + kUsed;
  ASSERT_LT(request, info.keepcost) << "the heap's top is smaller than expected";
  char* block = static_cast<char*>(std::malloc(request));
  ASSERT_NE(block, nullptr);
  const long before = anonHugeKb();
  for (size_t off = request - kUsed; off < request; off += 4096) block[off] = 1;
  const long grown = anonHugeKb() - before;
  std::free(block);
  if (hugePagesInUse() && possible) EXPECT_GE(grown, 32 * 1024) << memoryTuningSummary();
  else EXPECT_LT(grown, 8 * 1024) << memoryTuningSummary();
}
