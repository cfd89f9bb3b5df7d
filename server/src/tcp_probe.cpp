// TCP_INFO, read through the kernel's own header (glibc's netinet/tcp.h lacks the newer fields,
// and the two cannot be included together, so this file includes only the kernel's).
#include "splatcast/server/tcp_probe.h"

#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>

namespace splatcast::server {

std::optional<TcpSendState> tcp_send_state(int fd) {
  tcp_info info{};
  socklen_t length = sizeof(info);
  if (::getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &length) != 0) return std::nullopt;
  // Fields up to tcpi_snd_wnd are there since Linux 5.4; an older kernel fills less.
  if (length < offsetof(tcp_info, tcpi_snd_wnd) + sizeof(info.tcpi_snd_wnd)) return std::nullopt;
  TcpSendState state;
  state.peer_window = info.tcpi_snd_wnd;
  state.not_sent = info.tcpi_notsent_bytes;
  state.unacked = info.tcpi_bytes_sent - std::min<uint64_t>(info.tcpi_bytes_sent, info.tcpi_bytes_retrans + info.tcpi_bytes_acked);
  return state;
}

}  // namespace splatcast::server
