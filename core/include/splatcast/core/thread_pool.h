// A small persistent thread pool with a blocking parallel_for over index ranges.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace splatcast::core {

class ThreadPool {
 public:
  /// Starts `num_threads` workers in total, counting the calling thread (0 = hardware concurrency).
  explicit ThreadPool(unsigned num_threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  unsigned num_threads() const { return static_cast<unsigned>(workers_.size()) + 1; }

  /// Calls fn(begin, end) on disjoint chunks of [0, count) of about `grain` items, on all threads;
  /// returns when every chunk is done. Chunks are handed out dynamically; results must not depend
  /// on which thread runs a chunk. Not reentrant.
  void parallel_for(size_t count, size_t grain, const std::function<void(size_t, size_t)>& fn);

  /// A process-wide pool sized to the hardware.
  static ThreadPool& shared();

 private:
  void worker_loop();
  void drain(std::unique_lock<std::mutex>& lock);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(size_t, size_t)>* job_ = nullptr;
  size_t count_ = 0;
  size_t grain_ = 1;
  size_t next_ = 0;
  size_t generation_ = 0;
  unsigned busy_ = 0;
  bool stop_ = false;
};

/// parallel_for on `pool`, or fn(0, count) on the calling thread when `pool` is null.
inline void run_parallel(ThreadPool* pool, size_t count, size_t grain, const std::function<void(size_t, size_t)>& fn) {
  if (pool) {
    pool->parallel_for(count, grain, fn);
  } else if (count > 0) {
    fn(0, count);
  }
}

}  // namespace splatcast::core
