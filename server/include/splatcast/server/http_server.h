// HTTP and WebSocket on one port (Boost.Beast): the REST endpoints, the model downloads, the web
// client's static files, health, metrics, and the WebSocket session transport at /v1/session.
//
//   GET  /v1/avatars                 JSON list of hosted avatars (and the refused files)
//   GET  /v1/models/<sha256>         the .sca bytes: ETag, Cache-Control immutable, Range, HEAD
//   GET  /healthz, /readyz, /metrics liveness, readiness (503 while draining), Prometheus text
//   GET  /v1/session  (Upgrade)      WebSocket: one binary ClientMessage/ServerMessage per frame;
//                                    token in ?token= or "Authorization: Bearer"
//   GET  /<path>                     files of the web root (client-web/), see StaticFiles
//
// With a token secret, /v1/avatars and /v1/models need a valid token (any room or grant),
// /metrics answers loopback peers only (unless public_metrics), and the page, its files,
// /healthz and /readyz stay public (docs/decisions.md, "What a token-mode server serves").
#pragma once

#include <boost/asio/io_context.hpp>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "splatcast/core/result.h"
#include "splatcast/server/hub.h"

namespace splatcast::server {

struct HttpOptions {
  std::string bind = "127.0.0.1";
  uint16_t port = 8080;  // 0: an ephemeral port (see HttpServer::port)
  std::filesystem::path web_root;  // empty or missing: static files answer 404
  std::optional<std::string> secret;  // HS256 secret; none: the open (loopback) mode
  std::vector<std::string> allowed_origins;  // besides same-origin; "*" allows any
  size_t ws_max_frame_bytes = 64 * 1024;  // larger frames close the connection (1009)
  int ws_send_buffer_bytes = 0;            // SO_SNDBUF for WebSocket sockets; 0: the system's
  // A WebSocket connection that takes batches writes at most once per this window; what falls due
  // meanwhile goes out together, as one batch (WsSessionOptions::coalesce). 0: no wait.
  std::chrono::microseconds ws_coalesce{0};
  // Each I/O thread gathers the frames the fan-out hands it for this long, then writes each of its
  // viewers what is due in one write (one timer per thread; make_wake_group). 0: at once.
  std::chrono::microseconds ws_fanout_window{0};
  // The data frames a wake run writes go to the kernel in one io_uring submission per I/O thread
  // (ws_wire.h); off, or where the kernel refuses a ring: one sendmsg each.
  bool ws_send_ring = true;
  std::chrono::seconds idle_timeout{30};   // WebSocket keep-alive pings after this much silence
  bool public_metrics = false;  // with a secret: /metrics for every peer, not loopback only
  // Idle HTTP connections (waiting for a request) one peer address may hold; past it, its
  // oldest idle one (idle at least 1 s) is closed. 0: no cap.
  size_t max_idle_per_peer = 64;
  // The I/O contexts connections are spread over (round robin), each run by exactly one thread:
  // a connection's handlers run on its context's thread, so they need no strand, and the fan-out
  // wakes each thread's connections in one run (WakeGroup). Empty: `io` alone, which must then be
  // run by one thread. The acceptor and the server's timers stay on `io`.
  std::vector<boost::asio::io_context*> session_contexts;
};

/// Readiness and draining, shared with the gRPC side and main.
struct ServerState {
  std::atomic<bool> ready{false};
  std::atomic<bool> draining{false};
};

class HttpServer {
 public:
  static core::Result<std::unique_ptr<HttpServer>> start(boost::asio::io_context& io, Hub& hub, ServerState& state,
                                                         HttpOptions options);
  ~HttpServer();
  uint16_t port() const;
  /// Stops accepting connections (graceful shutdown, step one).
  void stop_accepting();

  struct Impl;

 private:
  explicit HttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Whether a WebSocket `origin` may connect to a server reached as `host` (same-origin, the
/// allowlist, and in open mode any loopback origin).
bool origin_allowed(std::string_view origin, std::string_view host, const std::vector<std::string>& allowed, bool open_mode);

}  // namespace splatcast::server
