// The WebSocket session (one Connection of the hub), started by the HTTP server once a request
// to /v1/session has passed its origin and token checks. Private to the server library.
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>

#include "splatcast/server/hub.h"

namespace splatcast::server {

struct WsSessionOptions {
  size_t max_frame_bytes = 64 * 1024;      // larger frames close the connection (1009)
  int send_buffer_bytes = 0;               // SO_SNDBUF; 0: the system's
  std::chrono::seconds idle_timeout{30};   // keep-alive pings after this much silence
  // The coalescing window: a session that takes batches starts a write at most once per window.
  // What falls due before the window has passed waits in the outbox — latest-wins keeps only each
  // stream's newest frame there, so a wait shorter than a frame period loses no frame — and goes
  // out with the rest as one batch, one write: fewer sends per delivered frame, at up to one window
  // of latency. 0 (the default): each wake writes what is due at once.
  std::chrono::microseconds coalesce{0};
};

/// The wake group of the connections on `context`, which one thread runs: a run is posted to it.
/// `send_ring`: the writes of a run go out in one io_uring submission (when the kernel gives one).
/// `window` > 0: a run starts that long after the first frame that wakes the group since the last
/// one, so what the fan-out hands the thread meanwhile — each viewer's frames of several streams —
/// goes out in one write per viewer (one timer per thread, not per viewer); 0: at once.
std::shared_ptr<WakeGroup> make_wake_group(boost::asio::io_context& context, bool send_ring,
                                           std::chrono::microseconds window = std::chrono::microseconds(0));
/// Whether that group's writes go through a ring.
bool has_send_ring(const WakeGroup& group);

/// Completes the WebSocket handshake of `request` on `socket` and runs the session until it ends;
/// the session keeps itself alive. `socket` is on a context that one thread runs, whose wake group
/// is `group`.
void start_ws_session(boost::asio::ip::tcp::socket&& socket, Hub& hub, const WsSessionOptions& options,
                      std::shared_ptr<WakeGroup> group, std::optional<TokenClaims> claims, std::string peer,
                      boost::beast::http::request<boost::beast::http::string_body> request);

}  // namespace splatcast::server
