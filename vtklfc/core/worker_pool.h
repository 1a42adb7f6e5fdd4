// A fixed pool of threads that runs one batch at a time: run(n, fn) calls fn(0..n-1)
// across the workers and the calling thread and returns when all calls are done. Used for
// the host side of page staging (cuda/cache/page_cache.cuh) and for a frame's page tests
// (lightfield/light_field_page_query.h). One batch at a time: run() must not be called
// from two threads at once.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace lfc {

class WorkerPool {
 public:
  /// threads counts the caller: threads - 1 workers are started (none for 1).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return int(workers_.size()) + 1; }
  /// fn(i) for every i < count; rethrows the first exception a call threw (the others
  /// still ran). Runs on the calling thread alone when there are no workers or one call.
  void run(std::size_t count, const std::function<void(std::size_t)>& fn);

 private:
  void work();
  void drain();
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, finished_;
  const std::function<void(std::size_t)>* fn_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  std::uint64_t generation_ = 0;
  int busy_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace lfc
