// What issue 22 found from outside, each tried again against the real server: gRPC sessions
// cancelled at every stage, a descriptor limit reached by idle connections, a model replaced in
// place under its content id, and viewers that stop reading at ordinary frame rates.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <fstream>
#include <thread>

#include "server/hostile_clients.h"
#include "server/server_process.h"
#include "splatcast/core/sha256.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/token.h"
#include "splatcast/session.grpc.pb.h"

namespace splatcast {
namespace {

using namespace std::chrono_literals;
using test::content_id;
using test::idle_connection;
using test::join;
using test::make_frame;
using test::metric;
using test::ServerProcess;
namespace fs = std::filesystem;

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

// ---- 1. cancelled gRPC sessions ------------------------------------------------------------------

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
      auto stub = proto::Splatcast::NewStub(channel);
      constexpr test::CancelAt kStages[] = {test::CancelAt::kBeforeJoin, test::CancelAt::kAfterWelcome, test::CancelAt::kMidWrite,
                                            test::CancelAt::kDeadline};
      for (int i = 0; i < 40; ++i) test::cancelled_session(*stub, "cancel", kStages[(i + t) % 4]);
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


// ---- 2. out of descriptors -----------------------------------------------------------------------

// Whether the server closed `fd` (a read returns 0 or an error within `timeout`).
bool closed_by_server(int fd, std::chrono::milliseconds timeout) {
  timeval tv{};
  tv.tv_sec = static_cast<long>(timeout.count() / 1000);
  tv.tv_usec = static_cast<long>(timeout.count() % 1000) * 1000;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char c;
  const ssize_t n = ::recv(fd, &c, 1, 0);
  return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
}

// The server started with a descriptor limit of `limit` (set around the fork: the child keeps it).
std::unique_ptr<ServerProcess> start_with_fd_limit(const std::string& tag, rlim_t limit, std::vector<std::string> args) {
  rlimit saved{};
  ::getrlimit(RLIMIT_NOFILE, &saved);
  rlimit low = saved;
  low.rlim_cur = std::min<rlim_t>(limit, saved.rlim_max);
  ::setrlimit(RLIMIT_NOFILE, &low);
  auto server = ServerProcess::start(tag, std::move(args));
  ::setrlimit(RLIMIT_NOFILE, &saved);
  return server;
}

size_t count_lines(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

TEST(Reliability, OutOfDescriptorsTheServerBacksOffShedsIdleConnectionsAndServes) {
  auto server = start_with_fd_limit("fd-limit", 160, {"--max-idle-per-peer", "0"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Publisher pub(server->http_port, "fds", 60);
  ASSERT_TRUE(pub.ok());
  auto viewer = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(viewer);
  ASSERT_TRUE(join(**viewer, "fds")->has_welcome());

  // Far more idle connections than the server has descriptors for, held for 3 s.
  std::vector<int> idle;
  for (int i = 0; i < 400; ++i) {
    const int fd = idle_connection(server->http_port);
    if (fd >= 0) idle.push_back(fd);
  }
  const auto t0 = std::chrono::steady_clock::now();
  uint64_t frames = 0;
  while (std::chrono::steady_clock::now() - t0 < 3s) {
    if (auto m = (*viewer)->receive(100ms); m && (m->has_frame() || m->has_batch())) ++frames;
  }
  // The viewer it had kept receiving; a newcomer still gets in (idle connections made room).
  ASSERT_EQ(server->poll(), -1) << "the server exited; its log ends:\n" << server->log_tail();
  EXPECT_GT(frames, 60u) << server->log_tail();
  EXPECT_FALSE((*viewer)->closed());
  auto newcomer = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(newcomer) << newcomer.message() << "\n" << server->log_tail();
  auto welcome = join(**newcomer, "fds");
  ASSERT_TRUE(welcome && welcome->has_welcome());
  EXPECT_GT(metric(server->http_port, "splatcast_accept_errors_total"), 0);
  EXPECT_GT(metric(server->http_port, "splatcast_idle_connections_shed_total"), 0);
  // Reported about once a second with a count, not once per failure (it was ~140,000 lines a second).
  const std::string log = server->log();
  const size_t reports = count_lines(log, "accept failed");
  EXPECT_GE(reports, 1u);
  EXPECT_LE(reports, 8u) << log.substr(0, 3000);
  size_t closed = 0;
  for (int fd : idle) {
    if (closed_by_server(fd, 1ms)) ++closed;
    ::close(fd);
  }
  EXPECT_GT(closed, 0u);
  EXPECT_EQ(server->terminate(15s), 0);
}

TEST(Reliability, OnePeerHoldsAtMostItsIdleCap) {
  auto server = ServerProcess::start("idle-cap", {"--max-idle-per-peer", "8"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  std::vector<int> first;
  for (int i = 0; i < 8; ++i) first.push_back(idle_connection(server->http_port));
  std::this_thread::sleep_for(1200ms);  // idle long enough to count as a hoard
  std::vector<int> second;
  for (int i = 0; i < 8; ++i) second.push_back(idle_connection(server->http_port));
  size_t first_closed = 0, second_closed = 0;
  for (int fd : first) first_closed += closed_by_server(fd, 500ms) ? 1 : 0;
  for (int fd : second) second_closed += closed_by_server(fd, 50ms) ? 1 : 0;
  EXPECT_EQ(first_closed, 8u) << "each newcomer past the cap closes the oldest idle connection";
  EXPECT_EQ(second_closed, 0u);
  EXPECT_LE(metric(server->http_port, "splatcast_http_idle_connections"), 9);  // the metrics request itself may count
  EXPECT_EQ(metric(server->http_port, "splatcast_idle_connections_shed_total"), 8);
  for (int fd : first) ::close(fd);
  for (int fd : second) ::close(fd);
}

// ---- 3. a model replaced under its content id ---------------------------------------------------

// GET the whole model: status, ETag and whether the body hashes to `id`.
struct Download {
  int status = 0;
  std::string etag;
  bool hashes_to_id = false;
  size_t size = 0;
};
Download download(uint16_t port, const std::string& id) {
  Download d;
  auto res = net::http_request("127.0.0.1", port, "GET", "/v1/models/" + id, {}, 10s, 64 << 20);
  if (!res) return d;
  d.status = res->status;
  d.etag = res->headers["etag"];
  d.size = res->body.size();
  d.hashes_to_id = core::Sha256::hex(std::as_bytes(std::span(res->body))) == id;
  return d;
}

// Each way an operator rewrites a served file: the old content id serves exactly its own bytes,
// and after SIGHUP the new content is served under its own id.
void replace_and_check(const std::string& how) {
  auto server = ServerProcess::start("replace-" + how, {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  const fs::path file = server->dir() / "avatars" / "small.sca";
  const std::string old_id = content_id();
  ASSERT_TRUE(download(server->http_port, old_id).hashes_to_id);

  core::ModelData d = test::small_demo();
  d.name = "changed";
  auto other = core::serialize_model(d).value();
  const std::string new_id = core::Sha256::hex(other);
  if (how == "cp") {  // truncate and rewrite the same inode, like cp over an existing file
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(other.data()), static_cast<std::streamsize>(other.size() / 2));
    out.flush();
    // Half-written: the old id must still serve the old bytes whole (a mapping would SIGBUS or
    // send the new bytes short).
    auto mid = download(server->http_port, old_id);
    EXPECT_EQ(mid.status, 200);
    EXPECT_TRUE(mid.hashes_to_id) << how << ": served " << mid.size << " bytes that do not hash to their id";
    out.write(reinterpret_cast<const char*>(other.data()) + other.size() / 2,
              static_cast<std::streamsize>(other.size() - other.size() / 2));
  } else if (how == "mv") {
    const fs::path tmp = server->dir() / "new.sca.tmp";
    std::ofstream(tmp, std::ios::binary).write(reinterpret_cast<const char*>(other.data()), static_cast<std::streamsize>(other.size()));
    fs::rename(tmp, file);
  } else {  // edit in place: a few bytes of the same file overwritten, size unchanged
    std::fstream io(file, std::ios::binary | std::ios::in | std::ios::out);
    io.seekp(static_cast<std::streamoff>(fs::file_size(file) - 64));
    io.write("edited in place by a careless operator, sixty-four bytes long....", 64);
  }
  auto after = download(server->http_port, old_id);
  EXPECT_EQ(after.status, 200) << how;
  EXPECT_TRUE(after.hashes_to_id) << how << ": the old id served bytes that do not hash to it";
  EXPECT_EQ(after.etag, "\"" + old_id + "\"") << how;

  server->signal(SIGHUP);
  ASSERT_TRUE(server->log_contains("SIGHUP: reloading")) << how;
  std::this_thread::sleep_for(300ms);
  if (how == "edit") {
    // The edited bytes break the file's checks (or its tensors): refused, and listed as such.
    EXPECT_TRUE(server->log_contains("refused")) << server->log();
  } else {
    auto fresh = download(server->http_port, new_id);
    EXPECT_EQ(fresh.status, 200) << how << server->log();
    EXPECT_TRUE(fresh.hashes_to_id) << how;
  }
  EXPECT_EQ(server->terminate(15s), 0);
}

TEST(Reliability, ModelCopiedOverServesItsOwnBytesUnderItsId) { replace_and_check("cp"); }
TEST(Reliability, ModelMovedOverServesItsOwnBytesUnderItsId) { replace_and_check("mv"); }
TEST(Reliability, ModelEditedInPlaceServesItsOwnBytesUnderItsId) { replace_and_check("edit"); }

// Two files with the same bytes: served once, and both the log and /v1/avatars say so.
TEST(Reliability, DuplicateAvatarFilesAreListed) {
  auto server = ServerProcess::start("dupes", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  fs::copy_file(server->dir() / "avatars" / "small.sca", server->dir() / "avatars" / "twin.sca");
  server->signal(SIGHUP);
  ASSERT_TRUE(server->log_contains("has the same content as small.sca")) << server->log();
  auto res = net::http_request("127.0.0.1", server->http_port, "GET", "/v1/avatars", {}, 10s, 1 << 20);
  ASSERT_TRUE(res);
  const auto json = nlohmann::json::parse(res->body);
  EXPECT_EQ(json["avatars"].size(), 1u);
  ASSERT_EQ(json["duplicates"].size(), 1u);
  EXPECT_EQ(json["duplicates"][0]["file"], "twin.sca");
  EXPECT_EQ(json["duplicates"][0]["same_as"], "small.sca");
}


// ---- 4. viewers that stop reading, cut by time ---------------------------------------------------

// A viewer over `transport` joins, reads for a second, stops reading while a 30 Hz publisher goes on:
// the Disconnect(SLOW_CONSUMER) it finds when it reads again, and the seconds the cut took.
std::pair<std::optional<proto::ServerMessage>, double> stop_reading_at_30hz(const std::string& transport) {
  auto server = ServerProcess::start("stall-" + transport, {});
  if (!server || !server->http_port) return {std::nullopt, -1};
  Publisher pub(server->http_port, "stall", 30);
  auto viewer = transport == "grpc" ? net::connect_grpc("127.0.0.1", server->grpc_port, {})
                                    : net::connect_websocket("127.0.0.1", server->http_port, {});
  auto other = net::connect_websocket("127.0.0.1", server->http_port, {});
  if (!viewer || !other || !join(**viewer, "stall") || !join(**other, "stall")) return {std::nullopt, -1};
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    while (!stop) (void)(*other)->receive(50ms);
  });
  const auto until = std::chrono::steady_clock::now() + 1s;
  while (std::chrono::steady_clock::now() < until) (void)(*viewer)->receive(50ms);
  (*viewer)->set_reading(false);
  const auto t0 = std::chrono::steady_clock::now();
  while (metric(server->http_port, "splatcast_slow_disconnects_total") < 1 && std::chrono::steady_clock::now() - t0 < 20s) {
    std::this_thread::sleep_for(20ms);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stop = true;
  reader.join();
  EXPECT_FALSE((*other)->closed()) << "the reading viewer was cut too";
  EXPECT_TRUE(server->log_contains("is not reading")) << server->log().substr(0, 3000);
  (*viewer)->set_reading(true);
  return {net::receive_until(**viewer, proto::ServerMessage::kDisconnect, 10s), seconds};
}

TEST(Reliability, WebSocketViewerThatStopsReadingAt30HzIsCutWithin2Seconds) {
  auto [d, seconds] = stop_reading_at_30hz("websocket");
  ASSERT_GE(seconds, 0);
  EXPECT_LT(seconds, 4.0) << "cut by time behind (2 s) plus the sweep, not by 64 KiB of bytes (14 s at 30 Hz)";
  ASSERT_TRUE(d) << "the Disconnect went out ahead of the close";
  EXPECT_EQ(d->disconnect().reason(), proto::DISCONNECT_SLOW_CONSUMER);
  std::printf("websocket viewer that stopped reading at 30 Hz: cut after %.2f s\n", seconds);
}

TEST(Reliability, GrpcViewerThatStopsReadingAt30HzGetsTheDisconnect) {
  auto [d, seconds] = stop_reading_at_30hz("grpc");
  ASSERT_GE(seconds, 0);
  EXPECT_LT(seconds, 4.0);
  ASSERT_TRUE(d) << "a Disconnect message, not only a CANCELLED status";
  EXPECT_EQ(d->disconnect().reason(), proto::DISCONNECT_SLOW_CONSUMER);
  std::printf("grpc viewer that stopped reading at 30 Hz: cut after %.2f s\n", seconds);
}

// A gRPC viewer that stops reading but keeps sending read-check answers it guesses (the small
// sequences a counter would give) is cut all the same: the checks' sequences cannot be guessed.
TEST(Reliability, ForgedReadCheckAnswersDoNotHideAViewerThatStoppedReading) {
  auto server = ServerProcess::start("forged-answers", {"--rate", "2000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Publisher pub(server->http_port, "forged", 30);
  auto stub = proto::Splatcast::NewStub(
      grpc::CreateChannel(fmt::format("127.0.0.1:{}", server->grpc_port), grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  auto stream = stub->Session(&context);
  proto::ClientMessage join_message;
  join_message.mutable_join()->set_room("forged");
  join_message.mutable_join()->set_answers_read_checks(true);
  ASSERT_TRUE(stream->Write(join_message));
  proto::ServerMessage m;
  while (stream->Read(&m) && !m.has_welcome()) {
  }
  // From here nothing is read; every 20 ms, answers for the checks 1 to 16 go out (what a counter
  // from 1 would have reached by now).
  const auto t0 = std::chrono::steady_clock::now();
  bool writing = true;
  while (writing && metric(server->http_port, "splatcast_slow_disconnects_total") < 1 && std::chrono::steady_clock::now() - t0 < 15s) {
    for (int k = 0; writing && k < 5; ++k) {
      for (uint64_t guess = 1; writing && guess <= 16; ++guess) {
        proto::ClientMessage answer;
        answer.mutable_read_check_answer()->set_sequence(guess);
        writing = stream->Write(answer);
      }
      std::this_thread::sleep_for(20ms);
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 4.0) << "forged answers kept a viewer that does not read connected";
  context.TryCancel();
  (void)stream->Finish();
}

// A viewer that reads in bursts but keeps up (400 ms stalls, well within the half slow timeout it
// has to answer a read check) is not behind.
TEST(Reliability, ViewerWithShortStallsIsNotCut) {
  auto server = ServerProcess::start("short-stalls", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Publisher pub(server->http_port, "stalls", 60);
  auto viewer = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(viewer);
  ASSERT_TRUE(join(**viewer, "stalls")->has_welcome());
  for (int i = 0; i < 8; ++i) {
    (*viewer)->set_reading(false);
    std::this_thread::sleep_for(400ms);
    (*viewer)->set_reading(true);
    const auto until = std::chrono::steady_clock::now() + 200ms;
    while (std::chrono::steady_clock::now() < until) (void)(*viewer)->receive(20ms);
  }
  EXPECT_FALSE((*viewer)->closed()) << (*viewer)->close_reason();
  EXPECT_EQ(metric(server->http_port, "splatcast_slow_disconnects_total"), 0);
}

// A viewer that reads, but at half the rate its frames come (30 of 60 messages a second), on the
// system's default socket buffers: the backlog would pile up in the kernels' buffers, out of
// latest-wins' reach, until the slow-consumer rule cut it (2 s behind after about 4 s). Instead the
// server holds its writes while it is behind and latest-wins thins its frames: after 8 s it is
// still connected, the frames it reads are recent, and the thinned ones were counted as dropped.
TEST(Reliability, AViewerReadingAtHalfTheFrameRateIsThinnedNotCut) {
  namespace beast = boost::beast;
  namespace asio = boost::asio;
  auto server = ServerProcess::start("half-rate", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Publisher pub(server->http_port, "half", 60);
  ASSERT_TRUE(pub.ok());
  asio::io_context io;
  asio::ip::tcp::socket socket(io);
  socket.connect({asio::ip::make_address("127.0.0.1"), server->http_port});
  beast::websocket::stream<asio::ip::tcp::socket> ws(std::move(socket));
  ws.handshake("127.0.0.1", "/v1/session");
  ws.binary(true);
  proto::ClientMessage join_message;
  join_message.mutable_join()->set_room("half");
  ws.write(asio::buffer(join_message.SerializeAsString()));

  beast::flat_buffer buffer;
  beast::error_code ec;
  int frames = 0, disconnects = 0;
  double last_second_max_age = 0;  // the oldest frame read in the last second, seconds
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  while (!ec && std::chrono::steady_clock::now() - t0 < 8s) {
    ws.read(buffer, ec);
    if (ec) break;
    proto::ServerMessage m;
    ASSERT_TRUE(m.ParseFromArray(buffer.cdata().data(), static_cast<int>(buffer.size())));
    buffer.consume(buffer.size());
    if (m.has_disconnect()) ++disconnects;
    if (m.has_frame()) {
      ++frames;
      const double age = (protocol::unix_time_us() - m.frame().capture_time_us()) * 1e-6;
      if (std::chrono::steady_clock::now() - t0 > 7s) last_second_max_age = std::max(last_second_max_age, age);
    }
    next += std::chrono::microseconds(33333);  // 30 messages a second
    std::this_thread::sleep_until(next);
  }
  EXPECT_FALSE(ec) << ec.message() << "\n" << server->log().substr(0, 4000);
  EXPECT_EQ(disconnects, 0);
  EXPECT_EQ(metric(server->http_port, "splatcast_slow_disconnects_total"), 0.0);
  EXPECT_GE(metric(server->http_port, "splatcast_slow_reader_holds_total"), 1.0);
  EXPECT_GT(metric(server->http_port, "splatcast_frames_dropped_total"), 60.0) << "thinned by latest-wins";
  EXPECT_GT(frames, 150);
  EXPECT_LT(last_second_max_age, 1.5) << "what it reads is recent, not a growing backlog";
  std::printf("viewer reading 30 of 60 frames a second: %d frames read in 8 s, the last second's oldest %.2f s old, %g dropped, %g holds\n",
              frames, last_second_max_age, metric(server->http_port, "splatcast_frames_dropped_total"),
              metric(server->http_port, "splatcast_slow_reader_holds_total"));
}

// SIGTERM does not wait the whole drain for a viewer that does not read.
TEST(Reliability, ShutdownDoesNotWaitForAViewerThatDoesNotRead) {
  auto server = ServerProcess::start("drain-stalled", {"--slow-timeout-ms", "60000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Publisher pub(server->http_port, "drain", 60);
  auto reader = net::connect_websocket("127.0.0.1", server->http_port, {});
  auto stalled = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(reader && stalled);
  ASSERT_TRUE(join(**reader, "drain")->has_welcome());
  ASSERT_TRUE(join(**stalled, "drain")->has_welcome());
  (*stalled)->set_reading(false);
  std::atomic<bool> stop{false};
  std::thread t([&] {
    while (!stop) (void)(*reader)->receive(50ms);
  });
  std::this_thread::sleep_for(1500ms);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(server->terminate(15s), 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stop = true;
  t.join();
  EXPECT_LT(seconds, 4.0) << "the drain waited for the stalled viewer (it waited 5 s)";
  std::printf("SIGTERM with a viewer that does not read: exited after %.2f s\n", seconds);
}


// ---- the should-fix list -----------------------------------------------------------------------

// A recording stopped by a full disk does not block the next one: once space is back, POST starts
// a new recording (it answered 201 with the dead one and recorded nothing).
TEST(Reliability, RecordingStoppedByAFullDiskDoesNotBlockANewOne) {
  const fs::path small = test::temp_dir("small-disk");
  if (std::system(fmt::format("mount -t tmpfs -o size=256k tmpfs {} 2>/dev/null", small.string()).c_str()) != 0) {
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root)";
  }
  struct Unmount {
    fs::path dir;
    ~Unmount() { (void)std::system(fmt::format("umount {}", dir.string()).c_str()); }
  } unmount{small};
  auto server = ServerProcess::start("full-disk", {"--recordings", small.string(), "--record-fsync-ms", "50", "--rate", "5000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto post = [&] { return net::http_request("127.0.0.1", server->http_port, "POST", "/v1/rooms/full/recording", {}, 10s, 1 << 20); };
  auto first = post();
  ASSERT_TRUE(first && first->status == 201) << (first ? first->body : first.message());
  const std::string first_id = nlohmann::json::parse(first->body)["id"];
  {
    Publisher pub(server->http_port, "full", 2000);
    ASSERT_TRUE(pub.ok());
    const auto t0 = std::chrono::steady_clock::now();
    bool dead = false;
    std::string last;
    while (!dead && std::chrono::steady_clock::now() - t0 < 20s) {
      std::this_thread::sleep_for(200ms);
      auto list = net::http_request("127.0.0.1", server->http_port, "GET", "/v1/recordings", {}, 10s, 1 << 20);
      last = list->body;
      const auto listed = nlohmann::json::parse(list->body);
      for (const auto& r : listed["recordings"]) {
        if (r["id"] == first_id && !r["active"].get<bool>() && !r["stopped"].get<std::string>().empty()) dead = true;
      }
    }
    ASSERT_TRUE(dead) << "the 256 KiB disk never filled: " << last;
  }
  fs::remove(small / (first_id + ".scr"));  // the operator makes room
  auto second = post();
  ASSERT_TRUE(second) << second.message();
  EXPECT_EQ(second->status, 201) << second->body;
  const auto info = nlohmann::json::parse(second->body);
  EXPECT_NE(info["id"], first_id) << "answered with the dead recording";
  EXPECT_TRUE(info["active"].get<bool>());
  EXPECT_TRUE(server->log_contains("its recording had stopped"));
}

// "Authorization: bearer …" (any case) is a bearer token (RFC 9110 §11.1); HEAD on a static file
// carries GET's headers; a file named with '%' is served by its encoding.
TEST(Reliability, BearerInAnyCaseHeadHeadersAndPercentNames) {
  EXPECT_EQ(protocol::bearer_token("Bearer abc"), "abc");
  EXPECT_EQ(protocol::bearer_token("bearer abc"), "abc");
  EXPECT_EQ(protocol::bearer_token("BEARER \t abc "), "abc");
  EXPECT_EQ(protocol::bearer_token("Basic abc"), "");
  EXPECT_EQ(protocol::bearer_token("Bearerabc"), "");
  EXPECT_EQ(protocol::bearer_token("Bearer"), "");

  auto server = ServerProcess::start("headers", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  std::ofstream(server->dir() / "100%.txt") << "one hundred percent";
  auto get = net::http_request("127.0.0.1", server->http_port, "GET", "/100%25.txt", {}, 10s, 1 << 20);
  ASSERT_TRUE(get);
  EXPECT_EQ(get->status, 200);
  EXPECT_EQ(get->body, "one hundred percent");
  auto head = net::http_request("127.0.0.1", server->http_port, "HEAD", "/100%25.txt", {}, 10s, 1 << 20);
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  for (const char* h : {"content-type", "cache-control", "x-content-type-options", "content-length"}) {
    EXPECT_EQ(head->headers[h], get->headers[h]) << h;
  }
  EXPECT_EQ(net::http_request("127.0.0.1", server->http_port, "GET", "/%252e%252e/x", {}, 10s, 1 << 20)->status, 400);
}

}  // namespace
}  // namespace splatcast

// ---- 5. the client library against a server that never answers ----------------------------------

namespace splatcast {
namespace {

// A listener that takes connections (the kernel's backlog does) and never says a word: the
// avatar list and model downloads of every client go through net::http_request, whose timeout
// must end the wait.
TEST(Reliability, HttpRequestsGiveUpAtTheirTimeoutOnAServerThatNeverAnswers) {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(listener, 8), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const uint16_t port = ntohs(addr.sin_port);
  const auto t0 = std::chrono::steady_clock::now();
  auto res = net::http_request("127.0.0.1", port, "GET", "/v1/avatars", {}, std::chrono::milliseconds(300), 1 << 20);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ::close(listener);
  ASSERT_FALSE(res) << "an answer from a silent server";
  EXPECT_NE(res.message().find("no answer within 300 ms"), std::string::npos) << res.message();
  EXPECT_LT(seconds, 3.0) << res.message();
}

}  // namespace
}  // namespace splatcast
