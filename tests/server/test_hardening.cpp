// The server as a hostile but fair user meets it (issue 12): static paths outside the web root,
// what a token-mode server serves without a token, a directory of bad avatars and its reload,
// truthful counters, subscribers that never read, and protocol abuse on both transports.
#include <gtest/gtest.h>
#include <signal.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <fstream>
#include <thread>

#include "server/server_process.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/sha256.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/token.h"

namespace splatcast {
namespace {

using namespace std::chrono_literals;
using test::metric;
using test::ServerProcess;
namespace fs = std::filesystem;

constexpr char kSecret[] = "hardening-secret-0123456789abcdef";

using test::content_id;
// A second valid avatar (other bytes, other content id).
const std::vector<std::byte>& other_avatar_bytes() {
  static const std::vector<std::byte> bytes = [] {
    core::ModelData d = test::small_demo();
    d.name = "other";
    return core::serialize_model(d).value();
  }();
  return bytes;
}

using test::make_frame;

using test::join;

std::string token(uint32_t grants = protocol::kGrantPublish | protocol::kGrantSubscribe) {
  const int64_t now = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  protocol::TokenClaims c;
  c.identity = "tester";
  c.room = "*";
  c.grants = grants;
  c.issued_at = now;
  c.not_before = now;
  c.expires = now + 600;
  return protocol::issue_token(c, kSecret);
}

void write_bytes(const fs::path& path, std::span<const std::byte> bytes) {
  ASSERT_TRUE(core::write_file_atomic(path, bytes, "test file"));
}

// ---- static files and what needs a token -------------------------------------------------------

TEST(Hardening, StaticPathsNeverLeaveTheWebRoot) {
  auto server = ServerProcess::start("static", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto get = [&](const std::string& target) { return net::http_request("127.0.0.1", server->http_port, "GET", target); };
  for (const std::string target : {"//etc/passwd", "///etc/passwd", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd", "/..%2f..%2fetc%2fpasswd",
                                   "/%252e%252e/etc/passwd", "/avatars/..\\..\\etc\\passwd", "/x%00.html"}) {
    auto r = get(target);
    ASSERT_TRUE(r) << target << ": " << r.message();
    EXPECT_EQ(r->status, 400) << target;
    EXPECT_EQ(r->body.find("root:"), std::string::npos) << target;
  }
  // A directory is answered (its index.html, or 404), never a dropped connection.
  auto dir = get("/avatars");
  ASSERT_TRUE(dir) << dir.message();
  EXPECT_EQ(dir->status, 404);
  auto dir_slash = get("/avatars/");
  ASSERT_TRUE(dir_slash) << dir_slash.message();
  EXPECT_EQ(dir_slash->status, 404);
  // A file of the web root is still served, with nosniff.
  auto file = get("/avatars/small.sca");
  ASSERT_TRUE(file) << file.message();
  EXPECT_EQ(file->status, 200);
  EXPECT_EQ(file->header("x-content-type-options"), "nosniff");
  EXPECT_GE(metric(server->http_port, "splatcast_static_refusals_total"), 8.0);
}

TEST(Hardening, TokenModeServesThePageButNotTheAvatarsWithoutAToken) {
  const auto secret_file = test::temp_dir("hardening-secret") / "secret";
  std::ofstream(secret_file) << kSecret << "\n";
  auto server = ServerProcess::start("token-mode", {"--secret-file", secret_file.string()});
  ASSERT_TRUE(server && server->http_port) << server->log();
  std::ofstream(server->dir() / "index.html") << "<!doctype html>the page";
  const uint16_t port = server->http_port;
  auto get = [&](const std::string& target, const std::vector<std::pair<std::string, std::string>>& headers = {}) {
    auto r = net::http_request("127.0.0.1", port, "GET", target, headers);
    EXPECT_TRUE(r) << target << ": " << r.message();
    return r ? r->status : -1;
  };
  EXPECT_EQ(get("//etc/passwd"), 400);  // the reported hole, without a token
  EXPECT_EQ(get("/"), 200);             // the page is public
  EXPECT_EQ(get("/healthz"), 200);
  EXPECT_EQ(get("/readyz"), 200);
  EXPECT_EQ(get("/metrics"), 200);      // from a loopback peer
  const std::string model = "/v1/models/" + content_id();
  EXPECT_EQ(get("/v1/avatars"), 401);
  EXPECT_EQ(get(model), 401);
  EXPECT_EQ(get(model, {{"Authorization", "Bearer not-a-token"}}), 401);
  const std::string t = token(protocol::kGrantSubscribe);
  EXPECT_EQ(get("/v1/avatars", {{"Authorization", "Bearer " + t}}), 200);
  EXPECT_EQ(get(model, {{"Authorization", "Bearer " + t}}), 200);
  EXPECT_EQ(get(model + "?token=" + t), 200);
  auto list = net::list_avatars_http("127.0.0.1", port, t);
  ASSERT_TRUE(list) << list.message();
  EXPECT_EQ(list->avatars_size(), 1);
  // The gRPC listing asks for a token as well.
  EXPECT_FALSE(net::list_avatars_grpc("127.0.0.1", server->grpc_port, ""));
  EXPECT_TRUE(net::list_avatars_grpc("127.0.0.1", server->grpc_port, t));
  // A page on another origin may ask (preflight) to send the token.
  auto options = net::http_request("127.0.0.1", port, "OPTIONS", model, {{"Origin", "https://app.example"}});
  ASSERT_TRUE(options);
  EXPECT_EQ(options->status, 204);
  EXPECT_NE(options->header("access-control-allow-headers").find("Authorization"), std::string::npos);
}

// ---- the avatars directory ---------------------------------------------------------------------

// small.sca (good), garbage.sca, implausible.sca (Gaussians kilometres wide), truncated.sca.
fs::path bad_avatar_dir(const std::string& tag, bool with_good) {
  const auto dir = test::temp_dir(tag) / "avatars";
  fs::create_directories(dir);
  const auto& good = test::small_demo_bytes();
  if (with_good) write_bytes(dir / "small.sca", good);
  std::string garbage(5000, 'x');
  write_bytes(dir / "garbage.sca", std::as_bytes(std::span(garbage)));
  auto model = core::ModelReader::parse(good).value();
  std::vector<std::byte> implausible = good;
  for (const auto& t : model.tensor_table()) {
    if (t.name == "log_scale") {
      const uint16_t fifteen = 0x4b80;  // 15.0 in f16
      std::memcpy(implausible.data() + t.offset, &fifteen, 2);
    }
  }
  write_bytes(dir / "implausible.sca", implausible);
  write_bytes(dir / "truncated.sca", std::span(good).first(good.size() / 2));
  return dir;
}

TEST(Hardening, BadAvatarsAreRefusedOneByOneAndTheRestServed) {
  const auto dir = bad_avatar_dir("bad-avatars", true);
  auto server = ServerProcess::start("bad-avatars", {"--avatars", dir.string()});
  ASSERT_TRUE(server && server->http_port) << (server ? server->log() : "");
  auto res = net::http_request("127.0.0.1", server->http_port, "GET", "/v1/avatars");
  ASSERT_TRUE(res) << res.message();
  const auto json = nlohmann::json::parse(res->body);
  ASSERT_EQ(json["avatars"].size(), 1u);
  EXPECT_EQ(json["avatars"][0]["content_id"], content_id());
  ASSERT_EQ(json["refused"].size(), 3u) << res->body;
  std::map<std::string, std::string> reasons;
  for (const auto& r : json["refused"]) reasons[r["file"].get<std::string>()] = r["reason"].get<std::string>();
  EXPECT_NE(reasons["garbage.sca"].find("magic"), std::string::npos) << reasons["garbage.sca"];
  EXPECT_NE(reasons["implausible.sca"].find("tensor 'log_scale': element 0 is 15"), std::string::npos) << reasons["implausible.sca"];
  EXPECT_NE(reasons["truncated.sca"].find("past the end of the file"), std::string::npos) << reasons["truncated.sca"];
  EXPECT_EQ(metric(server->http_port, "splatcast_avatars"), 1.0);
  EXPECT_EQ(metric(server->http_port, "splatcast_avatars_refused"), 3.0);
  const std::string log = server->log();
  for (const char* file : {"garbage.sca", "implausible.sca", "truncated.sca"}) {
    const std::string line = (dir / file).string() + " refused";
    EXPECT_NE(log.find(line), std::string::npos) << line;
    EXPECT_EQ(log.find(line), log.rfind(line)) << "logged twice: " << line;
  }
}

TEST(Hardening, StartFailsOnlyWhenNoAvatarIsValidOrStrict) {
  const auto all_bad = bad_avatar_dir("all-bad", false);
  auto none = ServerProcess::start("all-bad", {"--avatars", all_bad.string()});
  ASSERT_TRUE(none);
  EXPECT_EQ(none->http_port, 0);
  EXPECT_EQ(none->exit_status(), 1) << none->log();
  EXPECT_TRUE(none->log_contains("no avatar in " + all_bad.string() + " is valid")) << none->log();
  for (const char* file : {"garbage.sca", "implausible.sca", "truncated.sca"}) {
    EXPECT_TRUE(none->log_contains(file)) << "every refusal is named, not just the first: " << file;
  }
  const auto some_bad = bad_avatar_dir("strict", true);
  auto strict = ServerProcess::start("strict", {"--avatars", some_bad.string(), "--strict"});
  ASSERT_TRUE(strict);
  EXPECT_EQ(strict->http_port, 0);
  EXPECT_EQ(strict->exit_status(), 1) << strict->log();
  EXPECT_TRUE(strict->log_contains("--strict")) << strict->log();
}

TEST(Hardening, SighupReloadsAvatarsWithoutDroppingSessions) {
  const auto dir = test::temp_dir("reload") / "avatars";
  fs::create_directories(dir);
  write_bytes(dir / "small.sca", test::small_demo_bytes());
  auto server = ServerProcess::start("reload", {"--avatars", dir.string(), "--rate", "1000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  const uint16_t port = server->http_port;
  auto viewer = net::connect_websocket("127.0.0.1", port, {});
  auto pub = net::connect_grpc("127.0.0.1", server->grpc_port, {});
  ASSERT_TRUE(viewer && pub);
  ASSERT_TRUE(join(**viewer, "reload")->has_welcome());
  ASSERT_TRUE(join(**pub, "reload", content_id())->has_welcome());

  // Replace the avatar in use by another, and add a bad file: SIGHUP.
  const std::string other_id = core::Sha256::hex(other_avatar_bytes());
  write_bytes(dir / "other.sca", other_avatar_bytes());
  fs::remove(dir / "small.sca");
  std::string garbage(300, 'g');
  write_bytes(dir / "broken.sca", std::as_bytes(std::span(garbage)));
  server->signal(SIGHUP);
  auto announced = net::receive_until(**viewer, proto::ServerMessage::kAvatarsChanged, 10s);
  ASSERT_TRUE(announced) << server->log();
  ASSERT_EQ(announced->avatars_changed().avatars_size(), 1);
  EXPECT_EQ(announced->avatars_changed().avatars(0).content_id(), other_id);
  EXPECT_TRUE(server->log_contains("broken.sca refused"));
  EXPECT_EQ(metric(port, "splatcast_avatar_reloads_total"), 1.0);
  EXPECT_EQ(metric(port, "splatcast_avatars_refused"), 1.0);

  // The session goes on: the publisher of the removed avatar keeps publishing, and the model it
  // uses stays downloadable for those who join its room; new joins with it are refused.
  for (uint64_t s = 1; s <= 5; ++s) {
    proto::ClientMessage m;
    *m.mutable_frame() = make_frame(s);
    ASSERT_TRUE((*pub)->send(m));
    auto f = net::receive_until(**viewer, proto::ServerMessage::kFrame, 5s);
    ASSERT_TRUE(f) << "frame " << s;
    EXPECT_EQ(f->frame().sequence(), s);
  }
  auto still = net::http_request("127.0.0.1", port, "GET", "/v1/models/" + content_id());
  ASSERT_TRUE(still);
  EXPECT_EQ(still->status, 200);
  auto late = net::connect_websocket("127.0.0.1", port, {});
  ASSERT_TRUE(late);
  auto refused = join(**late, "reload", content_id());
  ASSERT_TRUE(refused && refused->has_error());
  EXPECT_EQ(refused->error().code(), proto::ERROR_UNKNOWN_AVATAR);
  auto list = net::list_avatars_http("127.0.0.1", port);
  ASSERT_TRUE(list);
  ASSERT_EQ(list->avatars_size(), 1);
  EXPECT_EQ(list->avatars(0).content_id(), other_id);

  // Once its last publisher is gone, the removed model is gone too.
  (*pub)->close();
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    auto r = net::http_request("127.0.0.1", port, "GET", "/v1/models/" + content_id());
    gone = r && r->status == 404;
    if (!gone) std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(gone);
  EXPECT_EQ(server->terminate(10s), 0) << server->log();
}

// ---- counters that tell the truth ----------------------------------------------------------------

TEST(Hardening, PublishSummaryCountsEveryFrameOnce) {
  auto server = ServerProcess::start("counters", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto viewer = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(viewer);
  ASSERT_TRUE(join(**viewer, "burst")->has_welcome());
  proto::Join j;
  j.set_room("burst");
  j.set_avatar_id(content_id());
  auto pub = net::GrpcPublisher::open("127.0.0.1", server->grpc_port, "", j);
  ASSERT_TRUE(pub) << pub.message();
  constexpr uint64_t kFrames = 3000;
  for (uint64_t s = 1; s <= kFrames; ++s) {
    auto f = make_frame(s);
    if (s % 500 == 0) f.mutable_pose()->resize(10);  // six malformed frames
    ASSERT_TRUE((*pub)->write(f));
  }
  auto summary = (*pub)->finish();
  ASSERT_TRUE(summary) << summary.message();
  // The burst is far over the 240/s (burst 480) limit: most frames never entered the room.
  EXPECT_GT(summary->frames_rate_limited(), 0u);
  EXPECT_EQ(summary->frames_accepted() + summary->frames_rejected() + summary->frames_rate_limited(), kFrames);
  EXPECT_LT(summary->frames_accepted(), kFrames / 2);
  EXPECT_LE(summary->frames_rejected(), 6u);
  // One viewer: each accepted frame was written to it or replaced by a newer one (latest-wins),
  // but for at most two still on their way (one queued, one being written).
  const uint64_t accounted = summary->viewer_frames_delivered() + summary->viewer_frames_superseded();
  EXPECT_LE(accounted, summary->frames_accepted());
  EXPECT_GE(accounted + 2, summary->frames_accepted());
  uint64_t received = 0;
  while (auto m = (*viewer)->receive(500ms)) received += m->has_frame() ? 1 : 0;
  EXPECT_GE(received, summary->viewer_frames_delivered());
  EXPECT_LE(received, summary->frames_accepted());
  EXPECT_GE(metric(server->http_port, "splatcast_messages_rate_limited_total"), static_cast<double>(summary->frames_rate_limited()));
  EXPECT_GE(metric(server->http_port, "splatcast_frames_dropped_total"), static_cast<double>(summary->viewer_frames_superseded()));
  EXPECT_EQ(metric(server->http_port, "splatcast_frames_in_total"), static_cast<double>(summary->frames_accepted()));
}

// ---- consumers that never read -----------------------------------------------------------------

TEST(Hardening, SubscriberThatNeverReadsIsFoundBeforeItsWritesStall) {
  // Default socket buffers on both sides: the kernel would absorb hundreds of kilobytes before a
  // write stalls; the unanswered read checks (and the unread bytes) give it away first.
  auto server = ServerProcess::start("never-reads", {"--rate", "5000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto idle = net::connect_websocket("127.0.0.1", server->http_port, {});
  auto good = net::connect_websocket("127.0.0.1", server->http_port, {});
  auto pub = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(idle && good && pub);
  ASSERT_TRUE(join(**idle, "idle")->has_welcome());
  ASSERT_TRUE(join(**good, "idle")->has_welcome());
  ASSERT_TRUE(join(**pub, "idle", content_id())->has_welcome());
  (*idle)->set_reading(false);
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    while (!stop) (void)(*good)->receive(50ms);
  });
  const auto t0 = std::chrono::steady_clock::now();
  bool detected = false;
  for (uint64_t s = 1; !detected && std::chrono::steady_clock::now() - t0 < 30s; ++s) {
    proto::ClientMessage m;
    *m.mutable_frame() = make_frame(s);
    ASSERT_TRUE((*pub)->send(m));
    std::this_thread::sleep_for(2ms);
    if (s % 100 == 0) detected = metric(server->http_port, "splatcast_slow_disconnects_total") >= 1.0;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stop = true;
  reader.join();
  ASSERT_TRUE(detected) << server->log();
  EXPECT_LT(seconds, 20.0) << "the ping timeout (30 s) would have found it first";
  EXPECT_TRUE(server->log_contains("is not reading")) << server->log();
  EXPECT_FALSE((*good)->closed());
  // The Disconnect went out ahead of the close: the reader finds it behind the frames it left.
  (*idle)->set_reading(true);
  auto d = net::receive_until(**idle, proto::ServerMessage::kDisconnect, 10s);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->disconnect().reason(), proto::DISCONNECT_SLOW_CONSUMER);
}

// ---- protocol abuse ----------------------------------------------------------------------------

TEST(Hardening, GrpcRefusalsMatchTheWebSocketsAndTheirStatusCodes) {
  auto server = ServerProcess::start("grpc-abuse", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto g = net::connect_grpc("127.0.0.1", server->grpc_port, {});
  ASSERT_TRUE(g);
  ASSERT_TRUE((*g)->send(proto::ClientMessage{}));  // empty: no body
  auto e = net::receive_until(**g, proto::ServerMessage::kError, 5s);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error().code(), proto::ERROR_BAD_MESSAGE);

  proto::Join bad_room;
  bad_room.set_room("no spaces allowed");
  bad_room.set_avatar_id(content_id());
  auto pub = net::GrpcPublisher::open("127.0.0.1", server->grpc_port, "", bad_room);
  ASSERT_TRUE(pub);
  auto summary = (*pub)->finish();
  ASSERT_FALSE(summary);
  EXPECT_NE(summary.message().find("status 3"), std::string::npos) << summary.message();  // INVALID_ARGUMENT
  proto::Join unknown_avatar;
  unknown_avatar.set_room("fine");
  unknown_avatar.set_avatar_id(std::string(64, 'a'));
  auto pub2 = net::GrpcPublisher::open("127.0.0.1", server->grpc_port, "", unknown_avatar);
  ASSERT_TRUE(pub2);
  auto summary2 = (*pub2)->finish();
  ASSERT_FALSE(summary2);
  EXPECT_NE(summary2.message().find("status 5"), std::string::npos) << summary2.message();  // NOT_FOUND
}

TEST(Hardening, WebSocketPingFloodEndsTheConnection) {
  namespace beast = boost::beast;
  namespace asio = boost::asio;
  auto server = ServerProcess::start("ping-flood", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  asio::io_context io;
  asio::ip::tcp::resolver resolver(io);
  beast::websocket::stream<asio::ip::tcp::socket> ws(io);
  asio::connect(ws.next_layer(), resolver.resolve("127.0.0.1", std::to_string(server->http_port)));
  ws.handshake("127.0.0.1", "/v1/session");
  ws.binary(true);
  std::atomic<int> pongs{0};
  ws.control_callback([&](beast::websocket::frame_type kind, beast::string_view) {
    if (kind == beast::websocket::frame_type::pong) ++pongs;
  });
  int sent = 0;
  beast::error_code ec;
  for (; sent < 5000 && !ec; ++sent) ws.ping({}, ec);
  // Read until the server closes (at once: the flood is not read to the end).
  beast::flat_buffer buffer;
  for (int i = 0; i < 100000 && !ec; ++i) {
    ws.read(buffer, ec);
    buffer.consume(buffer.size());
  }
  EXPECT_TRUE(ec) << "the connection stayed open after " << sent << " pings";
  EXPECT_LT(pongs.load(), 1000) << "pings are answered only within the message rate (burst 480)";
  EXPECT_TRUE(server->log_contains("WebSocket control frames beyond 240 messages per second"));
  EXPECT_EQ(metric(server->http_port, "splatcast_policy_disconnects_total"), 1.0);
  EXPECT_GE(metric(server->http_port, "splatcast_control_frames_total"), 480.0);
}

// Pings within the message rate from a peer that never reads its pongs, before any join (so no
// frames, no slow-consumer rule): the pongs fill the socket, then the session's queue of control
// bytes (64 KiB); past it the connection ends, and the rest of the server goes on.
TEST(Hardening, PingsWhosePongsAreNeverReadEndTheConnectionAtTheControlQueueBound) {
  namespace beast = boost::beast;
  namespace asio = boost::asio;
  // Small send buffers on the server's side: the socket fills after a few kilobytes.
  auto server = ServerProcess::start("unread-pongs", {"--ws-send-buffer", "4096"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  asio::io_context io;
  asio::ip::tcp::socket socket(io);
  socket.open(asio::ip::tcp::v4());
  socket.set_option(asio::socket_base::receive_buffer_size(4096));  // a small receive window too
  socket.connect({asio::ip::make_address("127.0.0.1"), server->http_port});
  beast::websocket::stream<asio::ip::tcp::socket> ws(std::move(socket));
  ws.handshake("127.0.0.1", "/v1/session");
  auto good = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(good);
  ASSERT_TRUE(join(**good, "pong-room")->has_welcome());

  // 200 pings a second (the limit is 240), 125 bytes each: 25 KB/s of pongs nobody reads.
  const beast::websocket::ping_data payload(std::string(125, 'p').c_str());
  const auto t0 = std::chrono::steady_clock::now();
  beast::error_code ec;
  int sent = 0;
  bool ended = false;
  while (!ec && !ended && std::chrono::steady_clock::now() - t0 < 30s) {
    ws.ping(payload, ec);
    ++sent;
    std::this_thread::sleep_for(5ms);
    if (sent % 50 == 0) ended = metric(server->http_port, "splatcast_connections{transport=\"websocket\"}") < 2.0;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(ended || ec) << "still open after " << sent << " pings in " << seconds << " s\n" << server->log();
  // Past the 64 KiB queue (plus what the two small socket buffers hold), well before 30 s.
  EXPECT_GT(sent, 64 * 1024 / 127) << "it ended before the pongs could have filled the queue";
  EXPECT_EQ(metric(server->http_port, "splatcast_policy_disconnects_total"), 0.0) << "not the ping flood rule";
  EXPECT_TRUE(server->log_contains("disconnected (No buffer space")) << server->log();
  // The other connection was not touched, and new ones are taken.
  EXPECT_FALSE((*good)->closed());
  auto next = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(next);
  ASSERT_TRUE(join(**next, "pong-room")->has_welcome());
}

}  // namespace
}  // namespace splatcast
