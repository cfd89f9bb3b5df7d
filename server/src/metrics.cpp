// Prometheus text exposition.
#include "splatcast/server/metrics.h"

#include <fmt/format.h>
#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>

namespace splatcast::server {

void Metrics::observe_fanout_latency(double seconds) {
  size_t b = 0;
  while (b < kBuckets.size() && seconds > kBuckets[b]) ++b;
  buckets_[b].fetch_add(1, std::memory_order_relaxed);
  latency_count_.fetch_add(1, std::memory_order_relaxed);
  latency_sum_ns_.fetch_add(static_cast<uint64_t>(seconds * 1e9), std::memory_order_relaxed);
}

std::string Metrics::render(int64_t rooms, int64_t participants) const {
  std::string out;
  auto metric = [&](const char* name, const char* type, const char* help, auto value, const char* labels = "") {
    out += fmt::format("# HELP {0} {1}\n# TYPE {0} {2}\n{0}{3} {4}\n", name, help, type, labels, value);
  };
  out += "# HELP splatcast_connections Open session connections by transport.\n# TYPE splatcast_connections gauge\n";
  out += fmt::format("splatcast_connections{{transport=\"websocket\"}} {}\n", ws_connections.load());
  out += fmt::format("splatcast_connections{{transport=\"grpc\"}} {}\n", grpc_connections.load());
  metric("splatcast_connections_total", "counter", "Session connections accepted.", connections_total.load());
  metric("splatcast_rooms", "gauge", "Rooms with at least one participant.", rooms);
  metric("splatcast_participants", "gauge", "Participants in all rooms.", participants);
  metric("splatcast_frames_in_total", "counter", "Pose frames accepted from publishers.", frames_in.load());
  metric("splatcast_frames_out_total", "counter", "Pose frames written to subscribers.", frames_out.load());
  metric("splatcast_frames_dropped_total", "counter", "Unsent frames replaced by a newer one (latest-wins) or discarded when their stream left.",
         frames_dropped.load());
  metric("splatcast_bytes_in_total", "counter", "Session message bytes received.", bytes_in.load());
  metric("splatcast_bytes_out_total", "counter", "Session message bytes written.", bytes_out.load());
  metric("splatcast_messages_refused_total", "counter", "Client messages answered with an Error.", messages_refused.load());
  metric("splatcast_messages_rate_limited_total", "counter", "Client messages dropped unread by the per-connection rate limit.",
         messages_rate_limited.load());
  metric("splatcast_frames_refused_total", "counter", "Pose frames refused (not joined, not increasing, invalid).",
         frames_refused.load());
  metric("splatcast_control_frames_total", "counter", "WebSocket control frames (pings) received.", control_frames_in.load());
  metric("splatcast_slow_disconnects_total", "counter", "Subscribers disconnected for not reading.", slow_disconnects.load());
  metric("splatcast_slow_reader_holds_total", "counter",
         "Times a WebSocket subscriber's writes were held until it read down its backlog (its frames thinned by latest-wins).",
         slow_reader_holds.load());
  metric("splatcast_read_checks_total", "counter",
         "Read checks sent (WebSocket pings, gRPC read_check messages) to confirm a subscriber reads what it is sent.",
         read_checks.load());
  metric("splatcast_read_checks_alone_total", "counter",
         "WebSocket read checks sent in a write of their own; the rest went out in the same write as frames.",
         read_checks_alone.load());
  metric("splatcast_policy_disconnects_total", "counter", "Connections closed for a protocol abuse (a ping flood).",
         policy_disconnects.load());
  metric("splatcast_idle_disconnects_total", "counter", "Connections closed for no sign of life within the idle timeout.",
         idle_disconnects.load());
  metric("splatcast_avatars", "gauge", "Avatars served (listed).", avatars_served.load());
  metric("splatcast_avatars_refused", "gauge", "Files of the avatars directory refused by the validator.",
         avatars_refused.load());
  metric("splatcast_avatar_reloads_total", "counter", "Reloads of the avatars directory (SIGHUP).", avatar_reloads.load());
  metric("splatcast_auth_refusals_total", "counter", "Handshakes and calls refused for their token or origin.",
         auth_refusals.load());
  metric("splatcast_http_requests_total", "counter", "HTTP requests served.", http_requests.load());
  metric("splatcast_static_refusals_total", "counter", "Static-file requests refused (bad path, or nothing under the web root).",
         static_refusals.load());
  metric("splatcast_model_bytes_served_total", "counter", "Model file bytes sent over HTTP.", model_bytes_served.load());
  metric("splatcast_batched_writes_total", "counter", "WebSocket writes that carried several messages (a batch).", batched_writes.load());
  metric("splatcast_batched_messages_total", "counter", "Messages carried in batches.", batched_messages.load());
  metric("splatcast_recordings_started_total", "counter", "Room recordings started (docs/recording.md).", recordings_started.load());
  metric("splatcast_bus_frames_out_total", "counter", "Frames published to other nodes.", bus_frames_out.load());
  metric("splatcast_bus_frame_bytes_out_total", "counter", "Payload bytes of the frames published to other nodes.",
         bus_frame_bytes_out.load());
  metric("splatcast_bus_frames_in_total", "counter", "Frames received from other nodes.", bus_frames_in.load());
  metric("splatcast_bus_events_out_total", "counter", "Room events published to other nodes.", bus_events_out.load());
  metric("splatcast_bus_reconnects_total", "counter", "Times the NATS connection was lost and made again (to the same or another server).",
         bus_reconnects.load());
  metric("splatcast_accept_errors_total", "counter", "Connections the HTTP port failed to accept (out of descriptors, mostly).",
         accept_errors.load());
  metric("splatcast_idle_connections_shed_total", "counter",
         "Idle HTTP connections closed to make room for new ones, or past their peer's idle cap.", idle_connections_shed.load());
  metric("splatcast_http_idle_connections", "gauge", "HTTP connections waiting for a request.",
         idle_connections_gauge ? idle_connections_gauge() : 0);
  metric("process_resident_memory_bytes", "gauge", "Resident set size.", resident_memory_bytes());
  const struct mallinfo2 heap = mallinfo2();
  metric("splatcast_heap_in_use_bytes", "gauge", "Bytes allocated on the heap (glibc mallinfo2), for memory per connection.",
         static_cast<uint64_t>(heap.uordblks + heap.hblkhd));
  metric("process_cpu_seconds_total", "counter", "User and system CPU time of the process.", cpu_seconds());

  out += "# HELP splatcast_fanout_latency_seconds Server receive of a frame to its write completing on a connection.\n";
  out += "# TYPE splatcast_fanout_latency_seconds histogram\n";
  uint64_t cumulative = 0;
  for (size_t b = 0; b < kBuckets.size(); ++b) {
    cumulative += buckets_[b].load();
    out += fmt::format("splatcast_fanout_latency_seconds_bucket{{le=\"{}\"}} {}\n", kBuckets[b], cumulative);
  }
  cumulative += buckets_[kBuckets.size()].load();
  out += fmt::format("splatcast_fanout_latency_seconds_bucket{{le=\"+Inf\"}} {}\n", cumulative);
  out += fmt::format("splatcast_fanout_latency_seconds_sum {}\n", static_cast<double>(latency_sum_ns_.load()) * 1e-9);
  out += fmt::format("splatcast_fanout_latency_seconds_count {}\n", latency_count_.load());
  return out;
}

double cpu_seconds() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return seconds(u.ru_utime) + seconds(u.ru_stime);
}

uint64_t resident_memory_bytes() {
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long long pages_total = 0, pages_resident = 0;
  const int n = std::fscanf(f, "%llu %llu", &pages_total, &pages_resident);
  std::fclose(f);
  if (n != 2) return 0;
  return static_cast<uint64_t>(pages_resident) * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace splatcast::server
