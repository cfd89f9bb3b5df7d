// Clients that misbehave the ways issue 22 found, shared by the reliability tests, the cluster
// tests and the soak: idle TCP connections that never send a request, and gRPC sessions their
// client abandons at every stage.
#pragma once

#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include "splatcast/session.grpc.pb.h"

namespace splatcast::test {

/// A plain TCP connection to `port` on loopback that sends nothing; -1 if connect failed.
inline int idle_connection(uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

/// Where a client abandons its gRPC Session.
enum class CancelAt {
  kBeforeJoin,    // cancelled before it sends anything
  kJoinSent,      // right after sending its join (the server may still be syncing the room)
  kAfterWelcome,  // once the Welcome is read
  kMidWrite,      // three frames read, then 100 ms unread while frames are written to it
  kDeadline,      // ended by a 300 ms deadline while it reads
};

/// One raw gRPC Session into `room` that its client abandons at `at`.
inline void cancelled_session(proto::Splatcast::Stub& stub, const std::string& room, CancelAt at) {
  using namespace std::chrono_literals;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + (at == CancelAt::kDeadline ? 300ms : 10s));
  auto stream = stub.Session(&context);
  if (at != CancelAt::kBeforeJoin) {
    proto::ClientMessage join;
    join.mutable_join()->set_room(room);
    stream->Write(join);
    proto::ServerMessage m;
    if (at != CancelAt::kJoinSent) {
      while (stream->Read(&m) && !m.has_welcome()) {
      }
    }
    if (at == CancelAt::kMidWrite) {
      for (int i = 0; i < 3 && stream->Read(&m); ++i) {
      }
      std::this_thread::sleep_for(100ms);  // frames pile up unread
    }
    if (at == CancelAt::kDeadline) {
      while (stream->Read(&m)) {
      }
    }
  }
  context.TryCancel();
  (void)stream->Finish();
}

}  // namespace splatcast::test
