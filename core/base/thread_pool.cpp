#include "base/thread_pool.h"

#include <atomic>
#include <exception>
#include <memory>

namespace parallax {

int defaultThreadCount() {
  unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 2 : static_cast<int>(n);
}

ThreadPool::ThreadPool(int threads) {
  if (threads <= 0) threads = defaultThreadCount();
  for (int i = 0; i < threads; ++i) {
    workers_.emplace_back([this] {
      for (;;) {
        std::function<void()> task;
        {
          std::unique_lock<std::mutex> lock(mutex_);
          cv_.wait(lock, [this] { return stop_ || !tasks_.empty(); });
          if (stop_ && tasks_.empty()) return;
          task = std::move(tasks_.front());
          tasks_.pop();
        }
        task();
      }
    });
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::submit(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks_.push(std::move(task));
  }
  cv_.notify_one();
}

void ThreadPool::parallelFor(size_t n, const std::function<void(size_t)>& fn) {
  parallelForWorker(n, [&](size_t i, int) { fn(i); });
}

void ThreadPool::parallelForWorker(size_t n, const std::function<void(size_t, int)>& fn) {
  if (n == 0) return;
  const int workers = std::min<int>(size(), static_cast<int>(n));
  if (workers <= 1) {
    for (size_t i = 0; i < n; ++i) fn(i, 0);
    return;
  }
  struct Shared {
    std::atomic<size_t> next{0};
    std::atomic<bool> failed{false};
    std::exception_ptr error;
    std::mutex m;
    std::condition_variable done_cv;
    int remaining = 0;
  };
  auto shared = std::make_shared<Shared>();
  shared->remaining = workers;
  for (int w = 0; w < workers; ++w) {
    submit([shared, n, w, &fn] {
      for (;;) {
        if (shared->failed) break;
        size_t i = shared->next.fetch_add(1);
        if (i >= n) break;
        try {
          fn(i, w);
        } catch (...) {
          std::lock_guard<std::mutex> lock(shared->m);
          if (!shared->error) shared->error = std::current_exception();
          shared->failed = true;
        }
      }
      std::lock_guard<std::mutex> lock(shared->m);
      if (--shared->remaining == 0) shared->done_cv.notify_all();
    });
  }
  std::unique_lock<std::mutex> lock(shared->m);
  shared->done_cv.wait(lock, [&] { return shared->remaining == 0; });
  if (shared->error) std::rethrow_exception(shared->error);
}

namespace {
std::unique_ptr<ThreadPool> g_pool;
std::mutex g_pool_mutex;
}  // namespace

ThreadPool& ThreadPool::global() {
  std::lock_guard<std::mutex> lock(g_pool_mutex);
  if (!g_pool) g_pool = std::make_unique<ThreadPool>();
  return *g_pool;
}

void ThreadPool::setGlobalThreads(int threads) {
  std::lock_guard<std::mutex> lock(g_pool_mutex);
  g_pool = std::make_unique<ThreadPool>(threads);
}

}  // namespace parallax
