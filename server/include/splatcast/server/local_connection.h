// A connection whose replies are taken at once, inside the process: the gRPC Publish call (a
// client stream with nothing to send back until its summary), the in-server demo publisher, and
// the envelope fuzzer. It keeps what a caller needs to know of the hub's answers.
#pragma once

#include <cstdint>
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

  /// Takes every queued message as written, noting errors, the Welcome and a Disconnect.
  void wake() override;
  void abort() override;

  uint64_t errors();
  std::string last_error();  // of the last Error or Disconnect
  bool welcomed();
  bool disconnected();
  uint32_t stream_id();  // this participant's stream, from its Welcome

 private:
  Metrics& metrics_;
  std::mutex mu_;
  uint64_t errors_ = 0;
  std::string last_error_;
  bool welcomed_ = false, disconnected_ = false;
  uint32_t stream_id_ = 0;
};

}  // namespace splatcast::server
