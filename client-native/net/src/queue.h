// The received-message queue both session clients share: bounded, with a close reason.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>

#include "splatcast/protocol/protocol.h"
#include "splatcast/session.pb.h"

namespace splatcast::net {

class MessageQueue {
 public:
  explicit MessageQueue(size_t max_queued) : max_(max_queued) {}

  void push(proto::ServerMessage message) {
    {
      std::lock_guard lock(mu_);
      if (queue_.size() >= max_) queue_.pop_front();  // the oldest goes: a test that never reads
      queue_.push_back({std::move(message), protocol::unix_time_us()});
    }
    cv_.notify_all();
  }
  void close(std::string reason) {
    {
      std::lock_guard lock(mu_);
      if (closed_) return;
      closed_ = true;
      reason_ = std::move(reason);
    }
    cv_.notify_all();
  }
  std::optional<proto::ServerMessage> pop(std::chrono::milliseconds timeout, int64_t* arrival_us) {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, timeout, [&] { return !queue_.empty() || closed_; });
    if (queue_.empty()) return std::nullopt;
    auto m = std::move(queue_.front());
    queue_.pop_front();
    if (arrival_us) *arrival_us = m.second;
    return std::move(m.first);
  }
  bool closed() const {
    std::lock_guard lock(mu_);
    return closed_;
  }
  std::string reason() const {
    std::lock_guard lock(mu_);
    return reason_;
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<proto::ServerMessage, int64_t>> queue_;  // with the arrival time (µs)
  size_t max_;
  bool closed_ = false;
  std::string reason_;
};

}  // namespace splatcast::net
