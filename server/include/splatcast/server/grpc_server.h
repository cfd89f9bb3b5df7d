// The gRPC transport (callback API): the bidirectional `Session` stream carries the same envelopes
// as a WebSocket connection, `Publish` takes a mocap push, `ListAvatars` lists the hosted avatars.
// grpc.health.v1 health checking and server reflection are on, so grpcurl works. The token goes in
// the "authorization: Bearer <jwt>" metadata.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "splatcast/core/result.h"
#include "splatcast/server/hub.h"

namespace splatcast::server {

struct GrpcOptions {
  std::string address = "127.0.0.1:50051";  // port 0: ephemeral (see GrpcServer::port)
  std::optional<std::string> secret;
  size_t max_receive_bytes = 64 * 1024;
};

class GrpcServer {
 public:
  static core::Result<std::unique_ptr<GrpcServer>> start(Hub& hub, GrpcOptions options);
  ~GrpcServer();
  int port() const;
  /// Health goes NOT_SERVING, open calls end (after the hub's Disconnect), new ones are refused.
  void shutdown(std::chrono::milliseconds deadline);

  struct Impl;

 private:
  explicit GrpcServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace splatcast::server
