// What issue 22 found from outside, each tried again against the real server: gRPC sessions
// cancelled at every stage, a descriptor limit reached by idle connections, a model replaced in
// place under its content id, and viewers that stop reading at ordinary frame rates.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <thread>

#include "server/server_process.h"
#include "splatcast/core/sha256.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/session.grpc.pb.h"

namespace splatcast {
namespace {

using namespace std::chrono_literals;
using test::content_id;
using test::make_frame;
using test::metric;
using test::ServerProcess;
namespace fs = std::filesystem;

std::optional<proto::ServerMessage> join(net::SessionClient& c, const std::string& room, const std::string& avatar = {}) {
  proto::ClientMessage m;
  m.mutable_join()->set_room(room);
  m.mutable_join()->set_avatar_id(avatar);
  if (!c.send(m)) return std::nullopt;
  for (;;) {
    auto r = c.receive(10s);
    if (!r) return std::nullopt;
    if (r->has_welcome() || r->has_error()) return r;
  }
}

// Waits until `name` reads `value` on the server's /metrics; the last value read.
double wait_metric(uint16_t port, const std::string& name, double value, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  double v = metric(port, name);
  while (v != value && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
    v = metric(port, name);
  }
  return v;
}

// A publisher sending frames at `hz` into `room` on its own thread while it lives.
class Publisher {
 public:
  Publisher(uint16_t port, const std::string& room, double hz) {
    auto c = net::connect_websocket("127.0.0.1", port, {});
    if (!c) return;
    client_ = std::move(c).value();
    if (!join(*client_, room, content_id())) return;
    thread_ = std::thread([this, hz] {
      for (uint64_t s = 1; !stop_; ++s) {
        proto::ClientMessage m;
        *m.mutable_frame() = make_frame(s);
        if (!client_->send(m)) break;
        sent_ = s;
        std::this_thread::sleep_for(std::chrono::microseconds(static_cast<int64_t>(1e6 / hz)));
      }
    });
  }
  ~Publisher() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  bool ok() const { return client_ != nullptr && thread_.joinable(); }
  uint64_t sent() const { return sent_; }

 private:
  std::unique_ptr<net::SessionClient> client_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> sent_{0};
};

proto::ClientMessage join_message(const std::string& room) {
  proto::ClientMessage m;
  m.mutable_join()->set_room(room);
  return m;
}

// ---- 1. cancelled gRPC sessions ------------------------------------------------------------------

// One raw gRPC Session cancelled by its client at `stage`: 0 before the join, 1 right after the
// Welcome, 2 while frames are being written to it (it stopped reading), 3 by a client deadline.
void cancelled_session(const std::shared_ptr<grpc::Channel>& channel, int stage) {
  auto stub = proto::Splatcast::NewStub(channel);
  grpc::ClientContext context;
  if (stage == 3) context.set_deadline(std::chrono::system_clock::now() + 400ms);
  auto stream = stub->Session(&context);
  if (stage == 0) {
    context.TryCancel();
    stream->Finish();
    return;
  }
  stream->Write(join_message("cancel"));
  proto::ServerMessage m;
  while (stream->Read(&m) && !m.has_welcome()) {
  }
  if (stage == 1) {
    context.TryCancel();
  } else if (stage == 2) {
    for (int i = 0; i < 5 && stream->Read(&m); ++i) {
    }
    std::this_thread::sleep_for(100ms);  // frames pile up in the call unread
    context.TryCancel();
  } else {
    while (stream->Read(&m)) {  // until the deadline ends it
    }
  }
  stream->Finish();
}

TEST(Reliability, CancelledGrpcSessionsLeaveAndShutdownEnds) {
  auto server = ServerProcess::start("grpc-cancel", {"--rate", "2000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Publisher pub(server->http_port, "cancel", 500);
  ASSERT_TRUE(pub.ok());
  auto watcher = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(watcher);
  ASSERT_TRUE(join(**watcher, "cancel")->has_welcome());
  std::atomic<bool> stop{false};
  std::thread drain([&] {
    while (!stop) (void)(*watcher)->receive(50ms);
  });
  ASSERT_EQ(wait_metric(server->http_port, "splatcast_participants", 2, 5s), 2);

  // 4 threads × 40 calls, every stage in turn, on 4 channels (as many clients would).
  std::vector<std::thread> clients;
  for (int t = 0; t < 4; ++t) {
    clients.emplace_back([&, t] {
      grpc::ChannelArguments args;
      args.SetInt("grpc.channel_id", t);  // a channel (connection) of its own
      auto channel = grpc::CreateCustomChannel(fmt::format("127.0.0.1:{}", server->grpc_port),
                                               grpc::InsecureChannelCredentials(), args);
      for (int i = 0; i < 40; ++i) cancelled_session(channel, (i + t) % 4);
    });
  }
  for (auto& c : clients) c.join();

  // Every cancelled session has left: the room holds the publisher and the watcher again, no
  // gRPC connection is counted, and the Welcome of a new joiner lists only those two.
  EXPECT_EQ(wait_metric(server->http_port, "splatcast_participants", 2, 10s), 2) << server->log().substr(0, 4000);
  EXPECT_EQ(wait_metric(server->http_port, "splatcast_connections{transport=\"grpc\"}", 0, 5s), 0);
  auto late = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(late);
  auto welcome = join(**late, "cancel");
  ASSERT_TRUE(welcome && welcome->has_welcome());
  EXPECT_EQ(welcome->welcome().participants_size(), 3);  // publisher, watcher, itself
  stop = true;
  drain.join();

  // And SIGTERM drains and exits 0 well within the drain time.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(server->terminate(15s), 0) << server->log().substr(0, 4000);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 7s);
}

// A Publish call cancelled at every stage: its participant leaves too.
TEST(Reliability, CancelledPublishCallsLeave) {
  auto server = ServerProcess::start("publish-cancel", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto channel = grpc::CreateChannel(fmt::format("127.0.0.1:{}", server->grpc_port), grpc::InsecureChannelCredentials());
  auto stub = proto::Splatcast::NewStub(channel);
  for (int i = 0; i < 60; ++i) {
    grpc::ClientContext context;
    if (i % 3 == 2) context.set_deadline(std::chrono::system_clock::now() + 200ms);
    proto::PublishSummary summary;
    auto writer = stub->Publish(&context, &summary);
    proto::PublishRequest first;
    first.mutable_join()->set_room("pubcancel");
    first.mutable_join()->set_avatar_id(content_id());
    if (i % 3 != 0) writer->Write(first);
    for (uint64_t s = 1; i % 3 != 0 && s <= 20; ++s) {
      proto::PublishRequest r;
      *r.mutable_frame() = make_frame(s);
      if (!writer->Write(r)) break;
    }
    if (i % 3 == 2) std::this_thread::sleep_for(250ms);
    else context.TryCancel();
    (void)writer->Finish();
  }
  EXPECT_EQ(wait_metric(server->http_port, "splatcast_participants", 0, 10s), 0) << server->log().substr(0, 4000);
  EXPECT_EQ(wait_metric(server->http_port, "splatcast_connections{transport=\"grpc\"}", 0, 5s), 0);
  EXPECT_EQ(server->terminate(15s), 0);
}

}  // namespace
}  // namespace splatcast
