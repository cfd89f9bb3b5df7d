// Client side of the protocol, for splatcast-client, splatcast-publish and the tests: HTTP requests
// (model downloads), and session connections over WebSocket or gRPC behind one interface.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "splatcast/core/result.h"
#include "splatcast/session.pb.h"

namespace splatcast::net {

/// ws://host:port[/path], http://host:port[/path] or grpc://host:port.
struct Endpoint {
  std::string scheme;
  std::string host;
  uint16_t port = 0;
  std::string target = "/";
};
core::Result<Endpoint> parse_url(std::string_view url);

struct HttpResponse {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? std::string() : it->second;
  }
};

/// The error kind of an HTTP status (401 kUnauthenticated, 403 kPermissionDenied, 404 kNotFound,
/// 413/429 kLimit, 400 kInvalidArgument, 503 kUnavailable, else kNetwork).
core::ErrorCode error_code_of_http(int status);

/// One HTTP/1.1 request on a fresh connection; the body is read up to `max_body` bytes.
core::Result<HttpResponse> http_request(const std::string& host, uint16_t port, const std::string& method,
                                        const std::string& target,
                                        const std::vector<std::pair<std::string, std::string>>& headers = {},
                                        std::chrono::milliseconds timeout = std::chrono::seconds(60),
                                        size_t max_body = 512u << 20);

struct SessionOptions {
  std::string token;                 // sent as ?token= (WebSocket) or authorization metadata (gRPC)
  std::string origin;                // WebSocket Origin header, if any
  std::string room;                  // sent as ?room= (WebSocket): a load balancer can keep a room on one node
  int receive_buffer_bytes = 0;      // SO_RCVBUF (WebSocket); 0: the system's
  size_t max_queued = 100000;        // received messages kept until receive() takes them
};

class SessionClient {
 public:
  virtual ~SessionClient() = default;
  virtual core::Status send(const proto::ClientMessage& message) = 0;
  /// Bytes as they are, one binary message (WebSocket only): for tests of malformed input.
  virtual core::Status send_raw(std::string bytes, bool text = false) = 0;
  /// The next message, waiting up to `timeout`; nullopt on timeout or once closed and drained.
  /// `arrival_us` gets the time it came off the network (µs since the epoch).
  virtual std::optional<proto::ServerMessage> receive(std::chrono::milliseconds timeout, int64_t* arrival_us = nullptr) = 0;
  /// Stops (false) or resumes reading from the network: a subscriber that falls behind.
  virtual void set_reading(bool reading) = 0;
  virtual bool closed() const = 0;
  /// Why the connection ended (close frame reason, gRPC status), once closed.
  virtual std::string close_reason() const = 0;
  virtual void close() = 0;
  /// Bytes of session messages received (payload only) and WebSocket frame overhead estimate.
  virtual uint64_t bytes_received() const = 0;
};

core::Result<std::unique_ptr<SessionClient>> connect_websocket(const std::string& host, uint16_t port,
                                                               const SessionOptions& options);
core::Result<std::unique_ptr<SessionClient>> connect_grpc(const std::string& host, uint16_t port,
                                                          const SessionOptions& options);
/// ws://host:port or grpc://host:port.
core::Result<std::unique_ptr<SessionClient>> connect_session(std::string_view url, const SessionOptions& options);

/// The first of `urls` (nodes of one deployment) that accepts, trying them in turn from `index`
/// with exponential backoff (100 ms doubling to 2 s, with jitter) until `give_up_at`. `index`
/// becomes the one connected to; a refusal of the handshake itself (a bad token) ends the tries.
core::Result<std::unique_ptr<SessionClient>> connect_with_backoff(const std::vector<std::string>& urls,
                                                                  const SessionOptions& options, size_t& index,
                                                                  std::chrono::steady_clock::time_point give_up_at);

/// The gRPC client-streaming Publish call: join once, then frames, then the server's summary.
class GrpcPublisher {
 public:
  static core::Result<std::unique_ptr<GrpcPublisher>> open(const std::string& host, uint16_t port, const std::string& token,
                                                           const proto::Join& join);
  virtual ~GrpcPublisher() = default;
  /// False once the server has ended the call (see finish() for why).
  virtual bool write(const proto::PoseFrame& frame) = 0;
  virtual core::Result<proto::PublishSummary> finish() = 0;
};

/// The value of an unlabelled sample `name` in a Prometheus text exposition (a server's /metrics).
std::optional<double> prometheus_value(const std::string& text, const std::string& name);

/// The hosted avatars: GET /v1/avatars, or the ListAvatars RPC.
/// `token` may be empty (an open server); with one it goes as "Authorization: Bearer".
core::Result<proto::AvatarList> list_avatars_http(const std::string& host, uint16_t port, const std::string& token = {});
core::Result<proto::AvatarList> list_avatars_grpc(const std::string& host, uint16_t port, const std::string& token);

/// Waits for the first message of `kind` (a ServerMessage body case), skipping others.
std::optional<proto::ServerMessage> receive_until(SessionClient& client, proto::ServerMessage::BodyCase kind,
                                                  std::chrono::milliseconds timeout);

}  // namespace splatcast::net
