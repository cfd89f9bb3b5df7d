// A connection whose replies are taken at once, inside the process: the gRPC Publish call (a
// client stream with nothing to send back until its summary), the in-server demo publisher, and
// the envelope fuzzer. It keeps what a caller needs to know of the hub's answers.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "splatcast/server/hub.h"

namespace splatcast::server {

class LocalConnection final : public Connection {
 public:
  LocalConnection(std::string transport, std::string peer, std::optional<TokenClaims> claims, const HubLimits& limits,
                  Metrics& metrics)
      : Connection(std::move(transport), std::move(peer), std::move(claims), limits), metrics_(metrics) {}

  /// Takes every queued message as written, noting errors, the Welcome and a Disconnect, then
  /// calls the answer callback (if any).
  void wake() override;
  /// Waits until the hub answered a join: a Welcome (true), or an Error or Disconnect (false).
  /// A join may be answered later than the call that made it (a room syncing with other nodes).
  bool wait_for_welcome(std::chrono::milliseconds timeout);
  /// Called, on whatever thread delivers it, after the hub queued something for this connection.
  void set_on_answer(std::function<void()> callback);
  void abort() override;

  uint64_t errors();
  std::string last_error();  // of the last Error or Disconnect
  proto::ErrorCode last_error_code();  // of the last Error (ERROR_UNSPECIFIED after a Disconnect)
  bool welcomed();
  bool disconnected();
  uint32_t stream_id();  // this participant's stream, from its Welcome

 private:
  Metrics& metrics_;
  std::mutex mu_;
  std::condition_variable answered_;
  std::function<void()> on_answer_;
  uint64_t errors_ = 0;
  std::string last_error_;
  proto::ErrorCode last_error_code_ = proto::ERROR_UNSPECIFIED;
  bool welcomed_ = false, disconnected_ = false;
  uint32_t stream_id_ = 0;
};

}  // namespace splatcast::server
