// ThreadPool: workers sleep on a condition variable and pull chunks of a range under one lock.
#include "splatcast/core/thread_pool.h"

#include <algorithm>

namespace splatcast::core {

ThreadPool::ThreadPool(unsigned num_threads) {
  if (num_threads == 0) num_threads = std::max(1u, std::thread::hardware_concurrency());
  for (unsigned i = 1; i < num_threads; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

ThreadPool& ThreadPool::shared() {
  static ThreadPool pool;
  return pool;
}

void ThreadPool::drain(std::unique_lock<std::mutex>& lock) {
  while (job_ != nullptr && next_ < count_) {
    const size_t begin = next_;
    const size_t end = std::min(count_, begin + grain_);
    next_ = end;
    const auto* job = job_;
    ++busy_;
    lock.unlock();
    (*job)(begin, end);
    lock.lock();
    --busy_;
  }
  if (busy_ == 0) done_.notify_all();
}

void ThreadPool::worker_loop() {
  std::unique_lock lock(mutex_);
  size_t seen = generation_;
  while (true) {
    wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    drain(lock);
  }
}

void ThreadPool::parallel_for(size_t count, size_t grain, const std::function<void(size_t, size_t)>& fn) {
  if (count == 0) return;
  grain = std::max<size_t>(1, grain);
  if (workers_.empty() || count <= grain) {
    fn(0, count);
    return;
  }
  std::unique_lock lock(mutex_);
  job_ = &fn;
  count_ = count;
  grain_ = grain;
  next_ = 0;
  ++generation_;
  wake_.notify_all();
  drain(lock);
  done_.wait(lock, [&] { return next_ >= count_ && busy_ == 0; });
  job_ = nullptr;
}

}  // namespace splatcast::core
