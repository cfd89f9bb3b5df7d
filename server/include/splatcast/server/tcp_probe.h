// What the kernel knows of a TCP connection's send side: how much the peer has not taken yet.
#pragma once

#include <cstdint>
#include <optional>

namespace splatcast::server {

struct TcpSendState {
  uint64_t peer_window = 0;  // the receive window the peer advertises now, bytes
  uint64_t not_sent = 0;     // in our send buffer, not yet sent
  uint64_t unacked = 0;      // sent, not yet acknowledged
};

/// TCP_INFO of a connected socket; nullopt where the kernel does not answer.
std::optional<TcpSendState> tcp_send_state(int fd);

}  // namespace splatcast::server
