// Two server nodes on one NATS server, all real processes on loopback: rooms that span nodes,
// late joiners on either node, and a node killed with SIGKILL.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <limits>
#include <thread>

#include "server/hostile_clients.h"
#include "server/server_process.h"
#include "splatcast/core/sha256.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/session.grpc.pb.h"

namespace splatcast {
namespace {

using namespace std::chrono_literals;
using test::ServerProcess;

uint16_t free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

// nats-server on a free loopback port, stopped with the test.
class NatsServer {
 public:
  // `extra`: more nats-server flags (a cluster's --cluster and --routes).
  explicit NatsServer(uint16_t port_ = 0, std::vector<std::string> extra = {}) {
    port = port_ ? port_ : free_port();
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<std::string> args = {"nats-server", "-a", "127.0.0.1", "-p", std::to_string(port)};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      const int devnull = open("/dev/null", O_WRONLY);
      dup2(devnull, 1);
      dup2(devnull, 2);
      execvp("nats-server", argv.data());
      _exit(127);
    }
    for (int i = 0; i < 200; ++i) {  // until it accepts
      const int fd = socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in addr{};
      addr.sin_family = AF_INET;
      addr.sin_port = htons(port);
      addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      const bool up = connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
      close(fd);
      if (up) return;
      std::this_thread::sleep_for(25ms);
    }
    port = 0;
  }
  ~NatsServer() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  std::string url() const { return fmt::format("nats://127.0.0.1:{}", port); }
  void kill_now() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  uint16_t port = 0;

 private:
  pid_t pid_ = -1;
};

using test::content_id;
std::unique_ptr<net::SessionClient> ws(const ServerProcess& s) {
  auto c = net::connect_websocket("127.0.0.1", s.http_port, {});
  EXPECT_TRUE(c) << c.message();
  return c ? std::move(*c) : nullptr;
}

std::optional<proto::Welcome> join(net::SessionClient& c, const std::string& room, bool publish) {
  proto::ClientMessage m;
  m.mutable_join()->set_room(room);
  if (publish) m.mutable_join()->set_avatar_id(content_id());
  if (!c.send(m)) return std::nullopt;
  auto w = net::receive_until(c, proto::ServerMessage::kWelcome, 10s);
  if (!w) return std::nullopt;
  return w->welcome();
}

core::Status send_frame(net::SessionClient& c, uint64_t seq) {
  core::PoseParams pose{};
  pose[0] = 0.001f * static_cast<float>(seq);
  proto::ClientMessage m;
  protocol::encode_pose(pose, *m.mutable_frame());
  m.mutable_frame()->set_sequence(seq);
  m.mutable_frame()->set_capture_time_us(protocol::unix_time_us());
  return c.send(m);
}

// Sends frames 1, 2, ... at 100 Hz on a thread of its own until stopped; `sent` is the last.
class FramePump {
 public:
  explicit FramePump(net::SessionClient& c) {
    thread_ = std::thread([this, &c] {
      for (uint64_t s = 1; !stop_; ++s) {
        (void)send_frame(c, s);
        sent = s;
        std::this_thread::sleep_for(10ms);
      }
    });
  }
  ~FramePump() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::atomic<uint64_t> sent{0};

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

std::vector<proto::PoseFrame> frames_until(net::SessionClient& c, uint64_t last_sequence, std::chrono::milliseconds timeout) {
  std::vector<proto::PoseFrame> out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline && (out.empty() || out.back().sequence() < last_sequence)) {
    auto m = c.receive(50ms);
    if (m && m->has_frame()) out.push_back(m->frame());
  }
  return out;
}

class Cluster : public ::testing::Test {
 protected:
  void SetUp() override {
    nats_ = std::make_unique<NatsServer>();
    ASSERT_NE(nats_->port, 0) << "nats-server did not start";
    a_ = ServerProcess::start("node-a", {"--nats", nats_->url(), "--node-id", "node-a"});
    b_ = ServerProcess::start("node-b", {"--nats", nats_->url(), "--node-id", "node-b"});
    ASSERT_TRUE(a_ && a_->http_port) << (a_ ? a_->log() : "");
    ASSERT_TRUE(b_ && b_->http_port) << (b_ ? b_->log() : "");
  }
  std::unique_ptr<NatsServer> nats_;
  std::unique_ptr<ServerProcess> a_, b_;
};

TEST_F(Cluster, RoomsSpanNodesAndLateJoinersGetTheLatestFrame) {
  auto viewer_a = ws(*a_);
  auto viewer_b = ws(*b_);
  ASSERT_TRUE(join(*viewer_a, "span", false));
  ASSERT_TRUE(join(*viewer_b, "span", false));
  auto publisher = ws(*a_);
  auto pw = join(*publisher, "span", true);
  ASSERT_TRUE(pw);
  // B learns of the publisher through the bus.
  auto joined = net::receive_until(*viewer_b, proto::ServerMessage::kParticipantJoined, 5s);
  ASSERT_TRUE(joined);
  const uint32_t stream = joined->participant_joined().participant().stream_id();
  EXPECT_NE(stream, 0u);
  // Lockstep (each frame received on both nodes before the next is sent): every frame must
  // arrive, whatever the load on the machine.
  std::vector<proto::PoseFrame> on_a, on_b;
  for (uint64_t s = 1; s <= 60; ++s) {
    ASSERT_TRUE(send_frame(*publisher, s));
    auto fa = frames_until(*viewer_a, s, 5s);
    auto fb = frames_until(*viewer_b, s, 5s);
    ASSERT_EQ(fa.size(), 1u) << "frame " << s << " on A";
    ASSERT_EQ(fb.size(), 1u) << "frame " << s << " on B";
    on_a.push_back(fa[0]);
    on_b.push_back(fb[0]);
  }
  for (size_t i = 0; i < 60; ++i) {
    EXPECT_EQ(on_b[i].sequence(), i + 1);  // the same frames, in order, on both nodes
    EXPECT_EQ(on_b[i].pose(), on_a[i].pose());
    EXPECT_EQ(on_b[i].stream_id(), stream);
    EXPECT_EQ(on_b[i].server_delay_us(), on_a[i].server_delay_us());  // stamped once, on A
  }

  // A late joiner on B (which already watches the room) gets the publisher and its latest frame.
  auto late = ws(*b_);
  auto w = join(*late, "span", false);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->participants_size(), 4);
  ASSERT_EQ(w->latest_frames_size(), 1);
  EXPECT_EQ(w->latest_frames(0).sequence(), 60u);

  // A room B has never seen: B asks A for it when its first participant joins.
  auto lone = ws(*a_);
  ASSERT_TRUE(join(*lone, "fresh", true));
  for (uint64_t s = 1; s <= 5; ++s) ASSERT_TRUE(send_frame(*lone, s));
  std::this_thread::sleep_for(200ms);
  auto first_on_b = ws(*b_);
  auto fw = join(*first_on_b, "fresh", false);
  ASSERT_TRUE(fw);
  EXPECT_EQ(fw->participants_size(), 2);
  ASSERT_EQ(fw->latest_frames_size(), 1);
  EXPECT_EQ(fw->latest_frames(0).sequence(), 5u);
  // ...and from then on receives its frames.
  ASSERT_TRUE(send_frame(*lone, 6));
  auto next = frames_until(*first_on_b, 6, 5s);
  ASSERT_FALSE(next.empty());
  EXPECT_EQ(next.back().sequence(), 6u);

  // A leave on A reaches B.
  lone->close();
  auto left = net::receive_until(*first_on_b, proto::ServerMessage::kParticipantLeft, 5s);
  ASSERT_TRUE(left);
  EXPECT_EQ(left->participant_left().stream_id(), fw->latest_frames(0).stream_id());
}

// gRPC sessions on B cancelled at every stage — before the join, while B syncs a room it has
// never seen from A, after the Welcome, while frames are written, by a deadline — all leave, on B
// and in the room A sees; both nodes then drain and exit 0 (issue 22).
TEST_F(Cluster, CancelledGrpcSessionsLeaveRoomsThatSpanNodes) {
  // Two publishers on A, ~230 frames a second each: writes to B's sessions are often in flight.
  auto publisher = ws(*a_);
  auto publisher2 = ws(*a_);
  ASSERT_TRUE(join(*publisher, "cancel", true));
  ASSERT_TRUE(join(*publisher2, "cancel", true));
  std::atomic<bool> stop{false};
  std::vector<std::thread> pumps;
  for (auto* p : {publisher.get(), publisher2.get()}) {
    pumps.emplace_back([&stop, p] {
      for (uint64_t s = 1; !stop; ++s) {
        (void)send_frame(*p, s);
        std::this_thread::sleep_for(std::chrono::microseconds(4300));
      }
    });
  }
  auto channel = grpc::CreateChannel(fmt::format("127.0.0.1:{}", b_->grpc_port), grpc::InsecureChannelCredentials());
  auto stub = proto::Splatcast::NewStub(channel);
  for (int i = 0; i < 50; ++i) {
    const auto at = static_cast<test::CancelAt>(i % 5);
    // A fresh room for the sessions that leave while B asks A for it.
    test::cancelled_session(*stub, at == test::CancelAt::kJoinSent ? fmt::format("fresh-{}", i) : "cancel", at);
  }
  // A newcomer on B finds the publishers and itself only; B counts no gRPC connection.
  auto late = ws(*b_);
  std::optional<proto::Welcome> w;
  for (int attempt = 0; attempt < 50; ++attempt) {
    w = join(*late, "cancel", false);
    ASSERT_TRUE(w);
    if (w->participants_size() == 3) break;
    late = ws(*b_);  // not yet: try again with a new connection
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(w->participants_size(), 3) << "cancelled sessions are still listed";
  double grpc_left = test::metric(b_->http_port, "splatcast_connections{transport=\"grpc\"}");
  for (int i = 0; i < 50 && grpc_left != 0; ++i) {
    std::this_thread::sleep_for(100ms);
    grpc_left = test::metric(b_->http_port, "splatcast_connections{transport=\"grpc\"}");
  }
  EXPECT_EQ(grpc_left, 0);
  stop = true;
  for (auto& t : pumps) t.join();
  EXPECT_EQ(b_->terminate(15s), 0) << b_->log().substr(0, 3000);
  EXPECT_EQ(a_->terminate(15s), 0);
}

TEST_F(Cluster, ViewersOfAKilledNodeMoveToTheOtherWithOnlyTheGapMissing) {
  auto publisher = ws(*b_);
  ASSERT_TRUE(join(*publisher, "fail", true));
  auto on_a = ws(*a_);
  auto on_b = ws(*b_);
  auto wa = join(*on_a, "fail", false);
  ASSERT_TRUE(wa);
  ASSERT_TRUE(join(*on_b, "fail", false));
  FramePump pump(*publisher);
  auto before = frames_until(*on_a, 20, 5s);
  ASSERT_FALSE(before.empty());

  a_->kill_now();
  const auto killed = std::chrono::steady_clock::now();
  // The viewer sees its connection drop and reconnects to B, as a client with a server list does.
  uint64_t last_before = before.back().sequence();
  while (!on_a->closed() && std::chrono::steady_clock::now() - killed < 5s) {
    if (auto m = on_a->receive(20ms); m && m->has_frame()) last_before = m->frame().sequence();
  }
  ASSERT_TRUE(on_a->closed());
  auto moved = ws(*b_);
  ASSERT_TRUE(moved);
  auto w = join(*moved, "fail", false);
  ASSERT_TRUE(w);
  auto after = frames_until(*moved, 0, 5s);  // the first frame after the move
  const auto resumed = std::chrono::steady_clock::now();
  ASSERT_FALSE(after.empty());
  EXPECT_LT(resumed - killed, 2s);
  auto more = frames_until(*moved, after.front().sequence() + 20, 5s);
  after.insert(after.end(), more.begin(), more.end());
  // Only the gap is missing: frames resume right after it and arrive in order.
  const uint64_t gap = after.front().sequence() - last_before;
  EXPECT_GE(gap, 1u);
  EXPECT_LE(gap, 250u);  // at most the ~2 s of the move at 100 Hz
  uint64_t missing_after_move = 0;
  for (size_t i = 1; i < after.size(); ++i) {
    ASSERT_GT(after[i].sequence(), after[i - 1].sequence());
    missing_after_move += after[i].sequence() - after[i - 1].sequence() - 1;
  }

  // The viewer that stayed on B lost nothing, and learns that A's participant is gone.
  std::vector<uint64_t> seen;
  std::optional<proto::ParticipantLeft> left;
  const auto until = std::chrono::steady_clock::now() + 6s;
  while (!left && std::chrono::steady_clock::now() < until) {
    auto m = on_b->receive(50ms);
    if (m && m->has_frame()) seen.push_back(m->frame().sequence());
    if (m && m->has_participant_left()) left = m->participant_left();
  }
  ASSERT_TRUE(left);
  EXPECT_EQ(left->participant_id(), wa->participant_id());
  ASSERT_GT(seen.size(), 100u);
  uint64_t missing_on_b = 0;
  for (size_t i = 1; i < seen.size(); ++i) {
    ASSERT_GT(seen[i], seen[i - 1]);
    missing_on_b += seen[i] - seen[i - 1] - 1;
  }
  // Outside the move nothing is lost that B did not replace by a newer frame (latest-wins, which a
  // loaded machine can trigger) and count.
  const double drops_on_b = test::metric(b_->http_port, "splatcast_frames_dropped_total");
  EXPECT_LE(static_cast<double>(missing_on_b + missing_after_move), drops_on_b);
  pump.stop();
  auto health = net::http_request("127.0.0.1", b_->http_port, "GET", "/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_NE(b_->log().find("node-a unheard"), std::string::npos);
}

// Three nats-servers joined by routes (a NATS cluster), a Splatcast node on each, and one room
// spanning all three. The NATS server under node C is killed mid-run: C reconnects to another
// member of the cluster and its viewer's frames resume in order; A and B lose nothing.
TEST(NatsCluster, ARoomSpansThreeNodesAndOutlivesANatsServer) {
  struct Member {
    uint16_t client = free_port(), route = free_port(), monitor = free_port();
  };
  std::array<Member, 3> m;
  std::vector<std::unique_ptr<NatsServer>> nats;
  for (size_t i = 0; i < 3; ++i) {
    std::string routes;
    for (size_t j = 0; j < 3; ++j) {
      if (j != i) routes += fmt::format("{}nats://127.0.0.1:{}", routes.empty() ? "" : ",", m[j].route);
    }
    nats.push_back(std::make_unique<NatsServer>(
        m[i].client, std::vector<std::string>{"--cluster", fmt::format("nats://127.0.0.1:{}", m[i].route), "--cluster_name",
                                              "splatcast-test", "--routes", routes, "-m", std::to_string(m[i].monitor)}));
    ASSERT_NE(nats.back()->port, 0) << "nats-server " << i << " did not start";
  }
  // The cluster is formed when every server has a route to both others (its /routez says so).
  const auto formed_by = std::chrono::steady_clock::now() + 15s;
  for (size_t i = 0; i < 3; ++i) {
    bool formed = false;
    while (!formed && std::chrono::steady_clock::now() < formed_by) {
      auto r = net::http_request("127.0.0.1", m[i].monitor, "GET", "/routez", {}, 2s);
      formed = r && r->status == 200 && r->body.find("\"num_routes\": 2") != std::string::npos;
      if (!formed) std::this_thread::sleep_for(100ms);
    }
    ASSERT_TRUE(formed) << "nats-server " << i << " has no routes to the other two";
  }

  // Each node on its own NATS server first, the other two after it.
  std::vector<std::unique_ptr<ServerProcess>> nodes;
  const char* names[] = {"node-a", "node-b", "node-c"};
  for (size_t i = 0; i < 3; ++i) {
    std::string urls = nats[i]->url();
    for (size_t j = 0; j < 3; ++j) {
      if (j != i) urls += "," + nats[j]->url();
    }
    nodes.push_back(ServerProcess::start(names[i], {"--nats", urls, "--node-id", names[i]}));
    ASSERT_TRUE(nodes.back() && nodes.back()->http_port) << (nodes.back() ? nodes.back()->log() : "");
  }
  auto publisher = ws(*nodes[0]);
  ASSERT_TRUE(join(*publisher, "span3", true));
  std::vector<std::unique_ptr<net::SessionClient>> viewers;
  for (size_t i = 0; i < 3; ++i) {
    viewers.push_back(ws(*nodes[i]));
    auto w = join(*viewers.back(), "span3", false);
    ASSERT_TRUE(w);
    // The publisher on A is on every node's roster: the room spans the cluster.
    EXPECT_TRUE(std::any_of(w->participants().begin(), w->participants().end(), [](const auto& p) { return p.stream_id() != 0; }))
        << "viewer on " << names[i];
  }
  FramePump pump(*publisher);
  std::array<std::vector<uint64_t>, 3> seen;
  std::array<bool, 3> left{};
  auto read_all = [&](size_t i, std::chrono::milliseconds wait) {
    while (auto msg = viewers[i]->receive(wait)) {
      if (msg->has_frame()) seen[i].push_back(msg->frame().sequence());
      if (msg->has_participant_left()) left[i] = true;
      wait = 0ms;
    }
  };
  const auto until_all = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < until_all &&
         std::any_of(seen.begin(), seen.end(), [](const auto& v) { return v.size() < 30; })) {
    for (size_t i = 0; i < 3; ++i) read_all(i, 10ms);
  }
  for (size_t i = 0; i < 3; ++i) ASSERT_GE(seen[i].size(), 30u) << "frames on " << names[i];

  nats[2]->kill_now();
  const uint64_t at_kill = pump.sent;
  // C's viewer sees frames again, newer than any sent before the kill, within a few seconds.
  const auto killed = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - killed < 10s && (seen[2].empty() || seen[2].back() < at_kill + 100)) {
    for (size_t i = 0; i < 3; ++i) read_all(i, 10ms);
  }
  const double resumed_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  pump.stop();
  for (size_t i = 0; i < 3; ++i) read_all(i, 200ms);
  ASSERT_FALSE(seen[2].empty());
  ASSERT_GE(seen[2].back(), at_kill + 100) << "node C's viewer stopped at frame " << seen[2].back() << "\n" << nodes[2]->log();
  EXPECT_GE(test::metric(nodes[2]->http_port, "splatcast_bus_reconnects_total"), 1.0) << nodes[2]->log();
  EXPECT_NE(nodes[2]->log().find("nats: reconnected to"), std::string::npos);
  // In order everywhere; on A and B nothing missing beyond latest-wins replacements they counted.
  std::array<uint64_t, 3> missing{};
  for (size_t i = 0; i < 3; ++i) {
    for (size_t k = 1; k < seen[i].size(); ++k) {
      ASSERT_GT(seen[i][k], seen[i][k - 1]) << names[i];
      missing[i] += seen[i][k] - seen[i][k - 1] - 1;
    }
    // C was not taken for lost (its heartbeats went on through the other server): nobody left.
    EXPECT_FALSE(left[i]) << "a participant left on " << names[i];
  }
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_LE(static_cast<double>(missing[i]), test::metric(nodes[i]->http_port, "splatcast_frames_dropped_total")) << names[i];
  }
  std::printf("cluster: 3 nats-servers, 3 nodes; node C's viewer had the 100th frame after the kill %.2f s later (1.00 s at "
              "100 Hz: no stall), %llu frames missed there\n",
              resumed_after, static_cast<unsigned long long>(missing[2]));
}

}  // namespace
}  // namespace splatcast
