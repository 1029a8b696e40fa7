#pragma once
// The one thread pool all stages use. parallelFor hands out indices dynamically,
// rethrows the first exception (including Cancelled) after all workers stopped.
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <queue>
#include <thread>
#include <vector>

namespace parallax {

class ThreadPool {
 public:
  explicit ThreadPool(int threads = 0);  // 0 = hardware concurrency
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()); }
  // Runs fn(i) for i in [0, n); fn(i, worker) variant gives the worker index for per-thread scratch.
  void parallelFor(size_t n, const std::function<void(size_t)>& fn);
  void parallelForWorker(size_t n, const std::function<void(size_t, int)>& fn);

  static ThreadPool& global();
  static void setGlobalThreads(int threads);

 private:
  void submit(std::function<void()> task);
  std::vector<std::thread> workers_;
  std::queue<std::function<void()>> tasks_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
};

int defaultThreadCount();

}  // namespace parallax
