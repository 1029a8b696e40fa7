// Built with ThreadSanitizer by tests/fuzz/run.sh: the thread pool under the patterns the stages
// use (nested-free parallel loops, shared results under a mutex, progress from every worker,
// exceptions and cancellation from inside a loop, the log written from many threads). Exits 1 on
// a wrong result; TSan makes it exit non-zero on any data race.
#include <atomic>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <thread>
#include <vector>

#include "base/error.h"
#include "base/log.h"
#include "base/progress.h"
#include "base/thread_pool.h"

using namespace parallax;

int main() {
  setLogLevel(LogLevel::Warning);
  int failures = 0;
  ThreadPool pool(4);
  // Sums by index, many rounds: every index exactly once.
  for (int round = 0; round < 200; ++round) {
    std::vector<int> hits(1000, 0);
    pool.parallelFor(hits.size(), [&](size_t i) { hits[i] += 1; });
    if (std::accumulate(hits.begin(), hits.end(), 0) != 1000) ++failures;
  }
  // Per-worker scratch, then a merge under a mutex (the matcher's and dense stage's pattern).
  std::vector<long> scratch(pool.size(), 0);
  long merged = 0;
  std::mutex m;
  pool.parallelForWorker(10000, [&](size_t i, int w) {
    scratch[w] += static_cast<long>(i);
    if (i % 100 == 0) {
      std::lock_guard<std::mutex> lock(m);
      merged += 1;
    }
  });
  if (std::accumulate(scratch.begin(), scratch.end(), 0L) != 10000L * 9999 / 2 || merged != 100) ++failures;
  // Progress from every worker, cancelled from another thread part way: Cancelled comes out of
  // parallelFor once all workers stopped, and nothing runs after.
  for (int round = 0; round < 50; ++round) {
    CancelToken token;
    std::atomic<int> reports{0}, ran{0};
    Progress progress([&](double, const std::string&) { reports.fetch_add(1); }, token);
    std::thread canceller([&] {
      while (ran.load() < 20) std::this_thread::yield();
      token.cancel();
    });
    bool cancelled = false;
    try {
      pool.parallelFor(100000, [&](size_t i) {
        progress.check();
        ran.fetch_add(1);
        progress.report(static_cast<double>(i) / 100000, "step");
        if (i % 64 == 0) logDebug("worker at ", i);
      });
    } catch (const Cancelled&) {
      cancelled = true;
    }
    canceller.join();
    const int after = ran.load();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!cancelled && after < 100000) ++failures;
    if (ran.load() != after) ++failures;  // a worker still running after parallelFor returned
  }
  // The first error thrown inside the loop is rethrown, once.
  try {
    pool.parallelFor(1000, [&](size_t i) {
      if (i == 500) throw Error("item 500", "bad");
    });
    ++failures;
  } catch (const Error& e) {
    if (std::string(e.what()) != "item 500: bad") ++failures;
  }
  // The global pool from several threads at once (GUI runner + viewport loading).
  std::vector<std::thread> users;
  std::atomic<long> total{0};
  for (int t = 0; t < 3; ++t)
    users.emplace_back([&] {
      for (int r = 0; r < 20; ++r) ThreadPool::global().parallelFor(100, [&](size_t i) { total.fetch_add(static_cast<long>(i)); });
    });
  for (auto& u : users) u.join();
  if (total.load() != 3L * 20 * 4950) ++failures;
  std::printf("tsan_threads: %s (%d failure(s))\n", failures ? "FAILED" : "ok", failures);
  return failures ? 1 : 0;
}
