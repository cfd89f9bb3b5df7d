// Server counters and the fan-out latency histogram, rendered in the Prometheus text format.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

namespace splatcast::server {

class Metrics {
 public:
  // Gauges
  std::atomic<int64_t> ws_connections{0};
  std::atomic<int64_t> grpc_connections{0};
  // Counters
  std::atomic<uint64_t> connections_total{0};
  std::atomic<uint64_t> frames_in{0};
  std::atomic<uint64_t> frames_out{0};
  std::atomic<uint64_t> frames_dropped{0};
  std::atomic<uint64_t> bytes_in{0};
  std::atomic<uint64_t> bytes_out{0};
  std::atomic<uint64_t> messages_refused{0};       // answered with an Error
  std::atomic<uint64_t> messages_rate_limited{0};  // dropped unread by the rate limit (frames included)
  std::atomic<uint64_t> frames_refused{0};         // pose frames refused (not joined, out of order, invalid)
  std::atomic<uint64_t> control_frames_in{0};      // WebSocket pings and other control frames
  std::atomic<uint64_t> slow_disconnects{0};
  std::atomic<uint64_t> slow_reader_holds{0};  // writes held for a peer reading slower than its frames come
  std::atomic<uint64_t> read_checks{0};        // read checks sent (WebSocket pings, gRPC ReadCheck messages)
  std::atomic<uint64_t> read_checks_alone{0};  // ... of them WebSocket pings in a write of their own
  std::atomic<uint64_t> policy_disconnects{0};
  std::atomic<uint64_t> idle_disconnects{0};
  std::atomic<uint64_t> auth_refusals{0};
  std::atomic<uint64_t> http_requests{0};
  std::atomic<uint64_t> static_refusals{0};
  std::atomic<uint64_t> model_bytes_served{0};
  std::atomic<uint64_t> recordings_started{0};
  // Writes that carried several messages (ServerMessage.batch), and the messages they carried.
  std::atomic<uint64_t> batched_writes{0};
  std::atomic<uint64_t> batched_messages{0};
  // The avatars directory (set after each load or reload).
  std::atomic<int64_t> avatars_served{0};
  std::atomic<int64_t> avatars_refused{0};
  std::atomic<uint64_t> avatar_reloads{0};
  // Between nodes (the NATS bus).
  std::atomic<uint64_t> bus_frames_out{0};
  std::atomic<uint64_t> bus_frame_bytes_out{0};  // payload bytes of those frames
  std::atomic<uint64_t> bus_frames_in{0};
  std::atomic<uint64_t> bus_events_out{0};
  std::atomic<uint64_t> bus_reconnects{0};  // the NATS connection was lost and made again
  // Descriptors: accept() failures (out of descriptors, mostly) and idle HTTP connections closed
  // to make room or past a peer's idle cap; the idle ones now, read at render time.
  std::atomic<uint64_t> accept_errors{0};
  std::atomic<uint64_t> idle_connections_shed{0};
  std::function<int64_t()> idle_connections_gauge;

  /// Time from the server receiving a frame to its write completing on one connection.
  void observe_fanout_latency(double seconds);

  /// The whole exposition; `rooms` and `participants` are read from the hub at render time.
  std::string render(int64_t rooms, int64_t participants) const;

  static constexpr std::array<double, 12> kBuckets = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                      0.05,   0.1,   0.25,   0.5,   1.0,  2.5};

 private:
  std::array<std::atomic<uint64_t>, kBuckets.size() + 1> buckets_{};
  std::atomic<uint64_t> latency_count_{0};
  std::atomic<uint64_t> latency_sum_ns_{0};
};

/// The process's resident set size in bytes (from /proc/self/statm), 0 where unavailable.
uint64_t resident_memory_bytes();
/// User + system CPU seconds of this process so far.
double cpu_seconds();

}  // namespace splatcast::server
