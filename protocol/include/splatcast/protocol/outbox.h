// Per-connection send queue: reliable control messages in order, and one latest-wins slot per
// pose stream (DESIGN.md §7). Messages are shared, serialised once for every subscriber.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "splatcast/session.pb.h"

namespace splatcast::protocol {

using Clock = std::chrono::steady_clock;

/// What became of one stream's frames across its viewers (the Publish summary).
struct StreamCounters {
  std::atomic<uint64_t> delivered{0};   // (viewer, frame) writes completed
  std::atomic<uint64_t> superseded{0};  // (viewer, frame) pairs replaced by a newer frame unsent
};

/// A server message and its bytes, encoded once and shared by every connection that sends it.
struct Encoded {
  proto::ServerMessage message;
  std::string bytes;
  std::shared_ptr<StreamCounters> counters;  // frames of a local publisher; null otherwise
};
using SharedMessage = std::shared_ptr<const Encoded>;

SharedMessage encode(proto::ServerMessage message, std::shared_ptr<StreamCounters> counters = nullptr);

class Outbox {
 public:
  explicit Outbox(size_t max_control_bytes) : max_control_bytes_(max_control_bytes) {}

  enum class Push {
    kQueued,     // queued; the outbox was empty before (the writer may need waking)
    kAppended,   // queued behind other pending messages
    kReplaced,   // a frame replaced an unsent older frame of the same stream (one drop)
    kOverflow,   // control bytes over the bound: the connection must go
  };

  Push push_control(SharedMessage message);
  /// A Disconnect goes first and nothing else is queued after it.
  void push_final(SharedMessage message);
  Push push_frame(uint32_t stream_id, SharedMessage message);
  /// Forgets the unsent frame of a stream that left.
  void drop_stream(uint32_t stream_id);

  /// The next message to write (control first, then frames in arrival order), or null. Marks a
  /// write as in flight from `now` until completed().
  SharedMessage pop(Clock::time_point now);
  /// Everything due, in the order pop() would give it, up to `max_messages` and `max_bytes` (at
  /// least one message): what one write can carry to a client that accepts batches. A Disconnect
  /// is never batched: it comes alone, as the last write.
  void pop_batch(Clock::time_point now, size_t max_messages, size_t max_bytes, std::vector<SharedMessage>& out);
  void completed();
  /// True when a write has been in flight since before now - timeout: the peer is not reading.
  bool stalled(Clock::time_point now, Clock::duration timeout) const;
  bool final_queued() const;
  bool empty() const;

  uint64_t dropped() const;

 private:
  mutable std::mutex mu_;
  size_t max_control_bytes_;
  std::deque<SharedMessage> control_;
  size_t control_bytes_ = 0;
  struct Slot {
    uint32_t stream_id;
    SharedMessage message;
  };
  std::deque<Slot> frames_;  // at most one per stream, in arrival order of the first unsent frame
  bool final_ = false;
  bool in_flight_ = false;
  Clock::time_point in_flight_since_{};
  uint64_t dropped_ = 0;
};

}  // namespace splatcast::protocol
