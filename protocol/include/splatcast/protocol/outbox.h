// Per-connection send queue: reliable control messages in order, and one latest-wins slot per
// pose stream (DESIGN.md §7). Messages are shared, serialised once for every subscriber.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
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
  // The same bytes as one server-to-client WebSocket message (a binary frame's header, then
  // `bytes`; never masked, so the same for every viewer): written as they are, one buffer per
  // viewer. Empty where the message was built by hand: the session frames it itself.
  std::string ws_frame;
  std::shared_ptr<StreamCounters> counters;  // frames of a local publisher; null otherwise
  int64_t received_us = 0;  // frames: when the server received it (capture + server delay), µs
};
using SharedMessage = std::shared_ptr<const Encoded>;

/// The header of one unfragmented, unmasked binary WebSocket message of `payload_bytes` (RFC 6455
/// §5.2: FIN and opcode 2, then a 7-bit length, or 126 and 16 bits, or 127 and 64 bits, network
/// order). Writes 2, 4 or 10 bytes to `out` and returns how many.
size_t ws_binary_header(uint64_t payload_bytes, uint8_t out[10]);
/// Fills `m.ws_frame` from `m.bytes`.
void add_ws_frame(Encoded& m);

/// `received_us`: a frame's receive time when its PoseFrame does not carry its capture time (a
/// delta's, pose_coding.h); by default capture + server delay.
SharedMessage encode(proto::ServerMessage message, std::shared_ptr<StreamCounters> counters = nullptr,
                     std::optional<int64_t> received_us = std::nullopt);

/// A frame's forms for viewers that take POSE_CODING_DELTA (pose_coding.h): its key frame, and
/// its delta from frame `reference` of the same stream when it has one. Shared like the frame.
struct CodedFrame {
  uint64_t sequence = 0;
  uint64_t reference = 0;
  SharedMessage key;
  SharedMessage delta;  // null: this frame goes to every viewer as a key frame
};
using SharedCodedFrame = std::shared_ptr<const CodedFrame>;

/// A FIFO on one ring that only ever grows: once it has held its working size, pushing and popping
/// allocate nothing (a std::deque frees and takes a block every few hundred bytes it moves through,
/// which the fan-out paid per subscriber).
template <class T>
class RingQueue {
 public:
  bool empty() const { return size_ == 0; }
  size_t size() const { return size_; }
  T& front() { return slots_[head_]; }
  const T& front() const { return slots_[head_]; }
  T& operator[](size_t i) { return slots_[(head_ + i) & (slots_.size() - 1)]; }
  void push_back(T value) {
    if (size_ == slots_.size()) grow();
    slots_[(head_ + size_) & (slots_.size() - 1)] = std::move(value);
    ++size_;
  }
  void pop_front() {
    slots_[head_] = T{};  // lets go of what the slot held
    head_ = (head_ + 1) & (slots_.size() - 1);
    --size_;
  }
  void clear() {
    while (size_ > 0) pop_front();
    head_ = 0;
  }
  /// Removes the elements `drop` picks, keeping the others in order; returns how many went.
  template <class Pred>
  size_t erase_if(Pred drop) {
    size_t kept = 0;
    for (size_t i = 0; i < size_; ++i) {
      if (drop((*this)[i])) continue;
      if (kept != i) (*this)[kept] = std::move((*this)[i]);
      ++kept;
    }
    for (size_t i = kept; i < size_; ++i) (*this)[i] = T{};
    const size_t removed = size_ - kept;
    size_ = kept;
    return removed;
  }

 private:
  void grow() {
    std::vector<T> bigger(slots_.empty() ? 4 : slots_.size() * 2);  // a power of two
    for (size_t i = 0; i < size_; ++i) bigger[i] = std::move((*this)[i]);
    slots_.swap(bigger);
    head_ = 0;
  }

  std::vector<T> slots_;
  size_t head_ = 0, size_ = 0;
};

class Outbox {
 public:
  explicit Outbox(size_t max_control_bytes) : max_control_bytes_(max_control_bytes) {}

  enum class Push {
    kQueued,     // queued; the outbox was empty before (the writer may need waking)
    kAppended,   // queued behind other pending messages
    kReplaced,   // a frame replaced an unsent older frame of the same stream (one drop)
    kKeptOlder,  // keep_older: queued behind its stream's unsent older frame, kept (write now)
    kOverflow,   // control bytes over the bound: the connection must go
  };

  Push push_control(SharedMessage message);
  /// A Disconnect goes first and nothing else is queued after it.
  void push_final(SharedMessage message);
  /// `coded`: the frame's forms for a viewer that takes deltas (set_delta_coding); without them
  /// such a viewer is sent `message` itself. `keep_older`: when the stream's older frame is unsent
  /// only because the writer waits (a fan-out window: nothing is in flight), it is kept and this
  /// one queued behind it (kKeptOlder: the writer should write now) — at most two per stream; a
  /// viewer with a write in flight is behind, and latest-wins replaces as always.
  Push push_frame(uint32_t stream_id, SharedMessage message, SharedCodedFrame coded = nullptr, bool keep_older = false);
  /// The viewer takes POSE_CODING_DELTA: each frame goes out as its delta when the delta's
  /// reference is the last frame of that stream this outbox let out, else as its key frame — so
  /// a frame latest-wins replaced, a late join or a periodic key costs one key frame and nothing
  /// else. Set at the join, before frames are pushed.
  void set_delta_coding(bool on) { delta_coding_.store(on, std::memory_order_relaxed); }
  bool delta_coding() const { return delta_coding_.load(std::memory_order_relaxed); }
  /// Frames let out as key frames to a viewer that takes deltas (the rest went as deltas).
  uint64_t key_frames_sent() const;
  /// Forgets the unsent frame of a stream that left (its ParticipantLeft, control, would
  /// otherwise overtake it); returns how many were discarded (0 to 2), counted as dropped.
  size_t drop_stream(uint32_t stream_id);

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
  RingQueue<SharedMessage> control_;
  size_t control_bytes_ = 0;
  struct Slot {
    uint32_t stream_id;
    SharedMessage message;
    SharedCodedFrame coded;
  };
  // The form of the slot's frame to write (the slot is being let out): see set_delta_coding.
  SharedMessage take_locked(Slot& slot);
  RingQueue<Slot> frames_;  // at most one per stream (two with keep_older), in arrival order
  std::atomic<bool> delta_coding_{false};
  struct Sent {
    uint32_t stream_id;
    uint64_t sequence;  // the last frame let out, when it can be a delta's reference; else 0
  };
  std::vector<Sent> sent_;  // per stream, for delta coding
  uint64_t key_frames_sent_ = 0;
  bool final_ = false;
  bool in_flight_ = false;
  Clock::time_point in_flight_since_{};
  uint64_t dropped_ = 0;
};

}  // namespace splatcast::protocol
