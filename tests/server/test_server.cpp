// Integration tests: a real splatcast-server on ephemeral ports, real WebSocket and gRPC clients.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <future>

#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <thread>

#include "server/server_process.h"
#include "splatcast/core/model_data.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/model_pack.h"
#include "splatcast/core/sha256.h"
#include "splatcast/net/client.h"
#include "splatcast/net/model_fetch.h"
#include "splatcast/core/motion.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/token.h"

namespace splatcast {
namespace {

using namespace std::chrono_literals;
using test::metric;
using test::ServerProcess;

constexpr char kSecret[] = "integration-secret-0123456789abcdef";

using test::content_id;
float root_x(const proto::PoseFrame& f) {
  core::PoseParams pose{};
  return protocol::decode_pose(f, pose) ? std::numeric_limits<float>::quiet_NaN() : pose[0];
}

using test::make_frame;

core::Status send_frame(net::SessionClient& c, uint64_t seq, float x = 0) {
  proto::ClientMessage m;
  *m.mutable_frame() = make_frame(seq, x);
  return c.send(m);
}

// Joins and returns the Welcome (or an Error, or nothing).
std::optional<proto::ServerMessage> join(net::SessionClient& c, const std::string& room, bool publish,
                                         proto::PoseCoding coding = proto::POSE_CODING_F16) {
  proto::ClientMessage m;
  m.mutable_join()->set_room(room);
  m.mutable_join()->set_pose_coding(coding);
  if (publish) m.mutable_join()->set_avatar_id(content_id());
  if (!c.send(m)) return std::nullopt;
  for (;;) {
    auto r = c.receive(10s);
    if (!r) return std::nullopt;
    if (r->has_welcome() || r->has_error()) return r;
  }
}

std::optional<proto::Error> next_error(net::SessionClient& c, std::chrono::milliseconds timeout = 5s) {
  auto m = net::receive_until(c, proto::ServerMessage::kError, timeout);
  if (!m) return std::nullopt;
  return m->error();
}

std::vector<proto::PoseFrame> frames(net::SessionClient& c, size_t n, std::chrono::milliseconds timeout = 10s) {
  std::vector<proto::PoseFrame> out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
    auto m = c.receive(100ms);
    if (m && m->has_frame()) out.push_back(m->frame());
  }
  return out;
}

class OpenServer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = ServerProcess::start("open", {"--rooms", "mixed,publishrpc,late,bad,rate,misc,delta"}).release();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(server_ && server_->http_port) << (server_ ? server_->log() : "no server"); }

  std::unique_ptr<net::SessionClient> ws(net::SessionOptions options = {}) {
    auto c = net::connect_websocket("127.0.0.1", server_->http_port, options);
    EXPECT_TRUE(c) << c.message();
    return c ? std::move(*c) : nullptr;
  }
  std::unique_ptr<net::SessionClient> grpc() {
    auto c = net::connect_grpc("127.0.0.1", server_->grpc_port, {});
    EXPECT_TRUE(c) << c.message();
    return c ? std::move(*c) : nullptr;
  }
  static ServerProcess* server_;
};
ServerProcess* OpenServer::server_ = nullptr;

TEST_F(OpenServer, PublishOverEitherTransportReachesBoth) {
  auto sub_ws = ws();
  auto sub_grpc = grpc();
  ASSERT_TRUE(join(*sub_ws, "mixed", false)->has_welcome());
  ASSERT_TRUE(join(*sub_grpc, "mixed", false)->has_welcome());

  auto pub = ws();
  auto welcome = join(*pub, "mixed", true);
  ASSERT_TRUE(welcome && welcome->has_welcome());
  // Lockstep (each frame received by both before the next is sent), so that latest-wins never
  // has an unsent frame to replace and every frame must arrive, on a loaded machine too.
  for (uint64_t s = 1; s <= 20; ++s) {
    ASSERT_TRUE(send_frame(*pub, s, 0.01f * static_cast<float>(s)));
    for (auto* sub : {sub_ws.get(), sub_grpc.get()}) {
      auto got = frames(*sub, 1);
      ASSERT_EQ(got.size(), 1u) << "frame " << s;
      EXPECT_EQ(got[0].sequence(), s);
      EXPECT_EQ(got[0].pose(), make_frame(s, 0.01f * static_cast<float>(s)).pose());
      EXPECT_FLOAT_EQ(root_x(got[0]), 0.01f * static_cast<float>(s));
      EXPECT_GE(got[0].server_delay_us(), 0);
    }
  }

  // A publisher on the gRPC session stream, seen over WebSocket.
  auto gpub = grpc();
  auto gw = join(*gpub, "mixed", true);
  ASSERT_TRUE(gw && gw->has_welcome());
  for (uint64_t s = 1; s <= 10; ++s) {
    ASSERT_TRUE(send_frame(*gpub, s, -1.0f));
    auto got = frames(*sub_ws, 1);
    ASSERT_EQ(got.size(), 1u) << "frame " << s;
    EXPECT_NE(got[0].stream_id(), 0u);
    EXPECT_FLOAT_EQ(root_x(got[0]), -1.0f);
    EXPECT_EQ(got[0].sequence(), s);
  }
}

TEST_F(OpenServer, DeltaViewersGetKeyFramesThenDeltasOnEitherTransport) {
  auto walk = core::procedural_motion("walk", 2.0, 30.0);
  ASSERT_TRUE(walk);
  auto sub_ws = ws();
  auto sub_grpc = grpc();
  auto plain = ws();
  ASSERT_TRUE(join(*sub_ws, "delta", false, proto::POSE_CODING_DELTA)->has_welcome());
  ASSERT_TRUE(join(*sub_grpc, "delta", false, proto::POSE_CODING_DELTA)->has_welcome());
  ASSERT_TRUE(join(*plain, "delta", false)->has_welcome());
  auto pub = ws();
  ASSERT_TRUE(join(*pub, "delta", true)->has_welcome());
  std::vector<proto::PoseFrame> sent;
  auto send = [&](uint64_t s) {
    proto::ClientMessage m;
    protocol::encode_pose(walk->frames[s % walk->frames.size()], *m.mutable_frame());
    m.mutable_frame()->set_sequence(s);
    m.mutable_frame()->set_capture_time_us(protocol::unix_time_us());
    sent.push_back(m.frame());
    return static_cast<bool>(pub->send(m));
  };
  // What a viewer must decode: the fixed-point pose of the f16 frame the server received.
  auto expected = [&](uint64_t s) {
    core::PoseParams received{}, out{};
    EXPECT_FALSE(protocol::decode_pose(sent[s - 1], received));
    protocol::from_fixed(protocol::to_fixed(received), out);
    return out;
  };
  protocol::PoseStreamDecoder ws_decoder, grpc_decoder;
  // Lockstep: the first frame is a key frame, the others deltas, on both transports; the viewer
  // that did not ask gets f16.
  for (uint64_t s = 1; s <= 12; ++s) {
    ASSERT_TRUE(send(s));
    for (auto [sub, decoder] : {std::pair{sub_ws.get(), &ws_decoder}, std::pair{sub_grpc.get(), &grpc_decoder}}) {
      auto got = frames(*sub, 1);
      ASSERT_EQ(got.size(), 1u) << "frame " << s;
      EXPECT_TRUE(got[0].pose().empty());
      ASSERT_FALSE(got[0].coded().empty());
      EXPECT_EQ(static_cast<uint8_t>(got[0].coded()[0]), s == 1 ? protocol::kCodedKey : protocol::kCodedDelta) << "frame " << s;
      core::PoseParams pose{};
      std::string why;
      ASSERT_EQ(decoder->decode(got[0], pose, &why), protocol::PoseDecode::kDecoded) << why;
      EXPECT_EQ(pose, expected(s)) << "frame " << s;
      EXPECT_EQ(decoder->capture_time_us(), sent[s - 1].capture_time_us());
      if (s > 1) {
        EXPECT_LT(got[0].ByteSizeLong(), 100u);
      }
    }
    auto got = frames(*plain, 1);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].pose(), sent[s - 1].pose());
  }
  // A burst the WebSocket viewer does not keep up with: whatever latest-wins replaced, every
  // frame that arrives decodes (a key frame follows a gap), and the last is the last sent.
  for (uint64_t s = 13; s <= 60; ++s) ASSERT_TRUE(send(s));
  core::PoseParams pose{};
  uint64_t last = 0;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (last < 60 && std::chrono::steady_clock::now() < deadline) {
    auto m = sub_ws->receive(100ms);
    if (!m || !m->has_frame()) continue;
    std::string why;
    ASSERT_EQ(ws_decoder.decode(m->frame(), pose, &why), protocol::PoseDecode::kDecoded) << "frame " << m->frame().sequence() << why;
    last = m->frame().sequence();
  }
  ASSERT_EQ(last, 60u);
  EXPECT_EQ(pose, expected(60));
}

TEST_F(OpenServer, PublishRpcStreamsIntoTheRoom) {
  auto sub = ws();
  ASSERT_TRUE(join(*sub, "publishrpc", false)->has_welcome());
  proto::Join j;
  j.set_room("publishrpc");
  j.set_avatar_id(content_id());
  auto pub = net::GrpcPublisher::open("127.0.0.1", server_->grpc_port, "", j);
  ASSERT_TRUE(pub) << pub.message();
  for (uint64_t s = 1; s <= 15; ++s) {
    ASSERT_TRUE((*pub)->write(make_frame(s)));
    std::this_thread::sleep_for(4ms);
  }
  auto bad = make_frame(16);
  bad.mutable_pose()->resize(10);
  ASSERT_TRUE((*pub)->write(bad));
  auto summary = (*pub)->finish();
  ASSERT_TRUE(summary) << summary.message();
  EXPECT_EQ(summary->frames_accepted(), 15u);
  EXPECT_EQ(summary->frames_rejected(), 1u);
  EXPECT_NE(summary->last_error().find("pose: 10 bytes"), std::string::npos) << summary->last_error();
  auto got = frames(*sub, 15);
  ASSERT_FALSE(got.empty());
  for (size_t i = 1; i < got.size(); ++i) EXPECT_GT(got[i].sequence(), got[i - 1].sequence());
  EXPECT_EQ(got.back().sequence(), 15u);
  // (Frames are sent faster than lockstep here, so latest-wins may replace a few on a busy machine.)
}

TEST_F(OpenServer, LateJoinerGetsStateAndLatestFrame) {
  auto pub = ws();
  ASSERT_TRUE(join(*pub, "late", true)->has_welcome());
  for (uint64_t s = 1; s <= 5; ++s) ASSERT_TRUE(send_frame(*pub, s, 2.5f));
  std::this_thread::sleep_for(200ms);
  auto late = grpc();
  auto w = join(*late, "late", false);
  ASSERT_TRUE(w && w->has_welcome());
  const auto& welcome = w->welcome();
  ASSERT_EQ(welcome.participants_size(), 2);
  bool found = false;
  for (const auto& p : welcome.participants()) {
    if (p.stream_id() != 0) {
      found = true;
      EXPECT_EQ(p.avatar().content_id(), content_id());
      EXPECT_EQ(p.avatar().url(), "/v1/models/" + content_id());
      EXPECT_EQ(p.avatar().size_bytes(), test::small_demo_bytes().size());
    }
  }
  EXPECT_TRUE(found);
  ASSERT_EQ(welcome.latest_frames_size(), 1);
  EXPECT_EQ(welcome.latest_frames(0).sequence(), 5u);
  EXPECT_FLOAT_EQ(root_x(welcome.latest_frames(0)), 2.5f);
}

TEST_F(OpenServer, ModelDownloadWithEtagRangeAndHead) {
  const std::string id = content_id();
  const auto& bytes = test::small_demo_bytes();
  auto list = net::list_avatars_http("127.0.0.1", server_->http_port);
  ASSERT_TRUE(list) << list.message();
  ASSERT_EQ(list->avatars_size(), 1);
  EXPECT_EQ(list->avatars(0).content_id(), id);

  auto full = net::http_request("127.0.0.1", server_->http_port, "GET", "/v1/models/" + id);
  ASSERT_TRUE(full) << full.message();
  EXPECT_EQ(full->status, 200);
  EXPECT_EQ(core::Sha256::hex(std::as_bytes(std::span(full->body.data(), full->body.size()))), id);
  EXPECT_EQ(full->header("etag"), "\"" + id + "\"");
  EXPECT_NE(full->header("cache-control").find("immutable"), std::string::npos);
  EXPECT_EQ(full->header("accept-ranges"), "bytes");

  auto cached = net::http_request("127.0.0.1", server_->http_port, "GET", "/v1/models/" + id, {{"If-None-Match", "\"" + id + "\""}});
  ASSERT_TRUE(cached);
  EXPECT_EQ(cached->status, 304);
  EXPECT_TRUE(cached->body.empty());

  auto part = net::http_request("127.0.0.1", server_->http_port, "GET", "/v1/models/" + id, {{"Range", "bytes=100-199"}});
  ASSERT_TRUE(part);
  EXPECT_EQ(part->status, 206);
  EXPECT_EQ(part->header("content-range"), fmt::format("bytes 100-199/{}", bytes.size()));
  ASSERT_EQ(part->body.size(), 100u);
  EXPECT_EQ(0, std::memcmp(part->body.data(), bytes.data() + 100, 100));

  auto tail = net::http_request("127.0.0.1", server_->http_port, "GET", "/v1/models/" + id, {{"Range", "bytes=-16"}});
  ASSERT_TRUE(tail);
  EXPECT_EQ(tail->status, 206);
  ASSERT_EQ(tail->body.size(), 16u);
  EXPECT_EQ(0, std::memcmp(tail->body.data(), bytes.data() + bytes.size() - 16, 16));

  auto beyond = net::http_request("127.0.0.1", server_->http_port, "GET", "/v1/models/" + id,
                                  {{"Range", fmt::format("bytes={}-", bytes.size())}});
  ASSERT_TRUE(beyond);
  EXPECT_EQ(beyond->status, 416);

  auto head = net::http_request("127.0.0.1", server_->http_port, "HEAD", "/v1/models/" + id);
  ASSERT_TRUE(head) << head.message();
  EXPECT_EQ(head->status, 200);
  EXPECT_EQ(head->header("content-length"), std::to_string(bytes.size()));
  EXPECT_TRUE(head->body.empty());

  auto missing = net::http_request("127.0.0.1", server_->http_port, "GET", "/v1/models/" + std::string(64, '0'));
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
}

TEST(PackedModels, TheNativeClientFetchesAPackedModelPartByPartWithAPreviewPerLevel) {
  // A server hosting the small demo packed (4 levels): the download asks for the header, the
  // head and each level with Range requests and offers a preview at each level but the last.
  auto packed = core::pack_model(core::to_model_data(test::small_demo_model()));
  ASSERT_TRUE(packed) << packed.message();
  auto server = ServerProcess::start("packed", {}, &*packed);
  ASSERT_TRUE(server && server->http_port);
  const std::string id = core::Sha256::hex(*packed);
  const net::Endpoint http{"http", "127.0.0.1", server->http_port, "/"};
  const auto cache = test::temp_dir("packed-download-cache");
  {
    net::ModelDownload d(id, http, "", cache);
    d.wait();
    ASSERT_FALSE(d.failure()) << d.failure()->message;
    EXPECT_EQ(d.previews_offered(), 3u);
    auto u = d.take();
    ASSERT_TRUE(u && u->final);
    EXPECT_EQ(u->model->content_id(), id);
    EXPECT_EQ(u->fetched.downloaded_bytes, packed->size());
    EXPECT_FALSE(u->fetched.from_cache);
    EXPECT_TRUE(d.finished());
  }
  {
    net::ModelDownload again(id, http, "", cache);  // the cache: no previews, nothing downloaded
    again.wait();
    auto u = again.take();
    ASSERT_TRUE(u && u->final);
    EXPECT_TRUE(u->fetched.from_cache);
    EXPECT_EQ(again.previews_offered(), 0u);
  }
  {
    net::ModelDownload whole(id, http, "", test::temp_dir("packed-download-whole"), false);
    whole.wait();
    EXPECT_EQ(whole.previews_offered(), 0u);
    auto u = whole.take();
    ASSERT_TRUE(u && u->final);
    EXPECT_EQ(u->fetched.downloaded_bytes, packed->size());
  }
  {
    net::ModelDownload wrong(std::string(64, 'a'), http, "", test::temp_dir("packed-download-missing"));
    wrong.wait();
    ASSERT_TRUE(wrong.failure());
    EXPECT_NE(wrong.failure()->message.find("404"), std::string::npos) << wrong.failure()->message;
  }
}

TEST_F(OpenServer, HealthMetricsAndMethods) {
  auto h = net::http_request("127.0.0.1", server_->http_port, "GET", "/healthz");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
  auto r = net::http_request("127.0.0.1", server_->http_port, "GET", "/readyz");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  auto m = net::http_request("127.0.0.1", server_->http_port, "GET", "/metrics");
  ASSERT_TRUE(m);
  for (const char* name : {"splatcast_connections{transport=\"websocket\"}", "splatcast_frames_in_total",
                           "splatcast_frames_dropped_total", "splatcast_fanout_latency_seconds_bucket",
                           "process_resident_memory_bytes"}) {
    EXPECT_NE(m->body.find(name), std::string::npos) << name;
  }
  auto post = net::http_request("127.0.0.1", server_->http_port, "POST", "/v1/avatars");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  auto traversal = net::http_request("127.0.0.1", server_->http_port, "GET", "/../etc/passwd");
  ASSERT_TRUE(traversal);
  EXPECT_EQ(traversal->status, 400);
  auto nothing = net::http_request("127.0.0.1", server_->http_port, "GET", "/no-such-file.js");
  ASSERT_TRUE(nothing);
  EXPECT_EQ(nothing->status, 404);
}

TEST_F(OpenServer, BadInputIsAnsweredWhileTheRoomGoesOn) {
  auto sub = grpc();
  ASSERT_TRUE(join(*sub, "bad", false)->has_welcome());
  auto pub = ws();
  ASSERT_TRUE(join(*pub, "bad", true)->has_welcome());
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    for (uint64_t s = 1; !stop; ++s) {
      (void)send_frame(*pub, s);
      std::this_thread::sleep_for(10ms);
    }
  });
  auto still_receiving = [&] { return frames(*sub, 3, 3s).size() == 3; };
  ASSERT_TRUE(still_receiving());

  auto bad = ws();
  auto expect_error = [&](proto::ErrorCode code, const std::string& fragment) {
    auto e = next_error(*bad);
    ASSERT_TRUE(e) << "no error for " << fragment;
    EXPECT_EQ(e->code(), code) << e->message();
    EXPECT_NE(e->message().find(fragment), std::string::npos) << e->message();
    EXPECT_TRUE(still_receiving()) << "after " << fragment;
  };
  ASSERT_TRUE(bad->send_raw(std::string(5000, 'x')));
  expect_error(proto::ERROR_MESSAGE_TOO_LARGE, "5000 bytes exceeds the limit of 4096");
  proto::ClientMessage j;
  j.mutable_join()->set_room("bad");
  j.mutable_join()->set_avatar_id(content_id());
  const std::string join_bytes = j.SerializeAsString();
  ASSERT_TRUE(bad->send_raw(join_bytes.substr(0, join_bytes.size() - 3)));
  expect_error(proto::ERROR_BAD_MESSAGE, "truncated or malformed protobuf");
  ASSERT_TRUE(bad->send_raw("{\"join\": 1}", true));
  expect_error(proto::ERROR_BAD_MESSAGE, "text frames are not accepted");
  ASSERT_TRUE(send_frame(*bad, 1));
  expect_error(proto::ERROR_NOT_JOINED, "join a room first");
  auto unknown = join(*bad, "nosuchroom", false);
  ASSERT_TRUE(unknown && unknown->has_error());
  EXPECT_EQ(unknown->error().code(), proto::ERROR_UNKNOWN_ROOM);
  auto invalid = join(*bad, "bad room", false);
  ASSERT_TRUE(invalid && invalid->has_error());
  EXPECT_EQ(invalid->error().code(), proto::ERROR_INVALID_ROOM);

  ASSERT_TRUE(join(*bad, "bad", true)->has_welcome());
  proto::ClientMessage f;
  *f.mutable_frame() = make_frame(1);
  f.mutable_frame()->mutable_pose()->pop_back();
  ASSERT_TRUE(bad->send(f));
  expect_error(proto::ERROR_INVALID_FRAME, "pose: 163 bytes");
  core::PoseParams nan_pose{};
  nan_pose[1] = std::numeric_limits<float>::quiet_NaN();
  *f.mutable_frame() = make_frame(2);
  protocol::encode_pose(nan_pose, *f.mutable_frame());
  ASSERT_TRUE(bad->send(f));
  expect_error(proto::ERROR_INVALID_FRAME, "pose[1]: not finite");
  core::PoseParams twisted{};
  twisted[6] = 7.0f;  // joint 1's axis-angle beyond 2π
  *f.mutable_frame() = make_frame(3);
  protocol::encode_pose(twisted, *f.mutable_frame());
  ASSERT_TRUE(bad->send(f));
  expect_error(proto::ERROR_INVALID_FRAME, "axis-angle");

  // The connection still works after all that.
  proto::ClientMessage ping;
  ping.mutable_ping()->set_client_time_us(42);
  ASSERT_TRUE(bad->send(ping));
  auto pong = net::receive_until(*bad, proto::ServerMessage::kPong, 5s);
  ASSERT_TRUE(pong);
  EXPECT_EQ(pong->pong().client_time_us(), 42);

  // Beyond the transport's hard cap (64 KiB) the connection is closed, and only it.
  ASSERT_TRUE(bad->send_raw(std::string(70 * 1024, 'x')));
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!bad->closed() && std::chrono::steady_clock::now() < deadline) (void)bad->receive(100ms);
  EXPECT_TRUE(bad->closed());
  EXPECT_TRUE(server_->log_contains("exceeded the locally configured limit"));
  EXPECT_TRUE(still_receiving());
  stop = true;
  publisher.join();
}

TEST_F(OpenServer, FloodsAreRateLimited) {
  auto c = ws();
  ASSERT_TRUE(join(*c, "rate", false)->has_welcome());
  proto::ClientMessage ping;
  ping.mutable_ping()->set_client_time_us(1);
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(c->send(ping));
  auto e = next_error(*c);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code(), proto::ERROR_RATE_LIMITED);
  std::this_thread::sleep_for(1s);
  while (c->receive(0ms)) {
  }
  ping.mutable_ping()->set_client_time_us(2);
  ASSERT_TRUE(c->send(ping));
  auto pong = net::receive_until(*c, proto::ServerMessage::kPong, 5s);
  ASSERT_TRUE(pong);
  EXPECT_EQ(pong->pong().client_time_us(), 2);
}

// grpc.health.v1 and server reflection answer, so grpcurl and load balancers work. Called through
// the generic stub with hand-encoded requests: the project does not ship those services' stubs.
TEST_F(OpenServer, GrpcHealthAndReflection) {
  auto channel = grpc::CreateChannel(fmt::format("127.0.0.1:{}", server_->grpc_port), grpc::InsecureChannelCredentials());
  grpc::GenericStub stub(channel);
  for (const std::string& service : std::vector<std::string>{"", "splatcast.proto.Splatcast"}) {
    std::string request;
    if (!service.empty()) request = std::string("\x0a") + static_cast<char>(service.size()) + service;  // HealthCheckRequest.service
    grpc::Slice slice(request);
    grpc::ByteBuffer in(&slice, 1), out;
    grpc::ClientContext context;
    std::promise<grpc::Status> done;
    stub.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &in, &out,
                   [&](grpc::Status status) { done.set_value(status); });
    const grpc::Status status = done.get_future().get();
    ASSERT_TRUE(status.ok()) << status.error_message();
    std::vector<grpc::Slice> slices;
    ASSERT_TRUE(out.Dump(&slices).ok());
    std::string reply;
    for (auto& sl : slices) reply += std::string(reinterpret_cast<const char*>(sl.begin()), sl.size());
    EXPECT_EQ(reply, std::string("\x08\x01", 2)) << "status SERVING for '" << service << "'";
  }

  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  auto call = stub.PrepareCall(&context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag = nullptr;
  bool ok = false;
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  grpc::Slice slice(std::string("\x3a\x00", 2));  // list_services: ""
  grpc::ByteBuffer request(&slice, 1), response;
  call->Write(request, reinterpret_cast<void*>(2));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  call->Read(&response, reinterpret_cast<void*>(3));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string reply;
  for (auto& sl : slices) reply += std::string(reinterpret_cast<const char*>(sl.begin()), sl.size());
  EXPECT_NE(reply.find("splatcast.proto.Splatcast"), std::string::npos);
  EXPECT_NE(reply.find("grpc.health.v1.Health"), std::string::npos);
  context.TryCancel();
  grpc::Status finished;
  call->Finish(&finished, reinterpret_cast<void*>(4));
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
}

TEST_F(OpenServer, OriginAllowlist) {
  net::SessionOptions evil;
  evil.origin = "http://evil.example";
  auto refused = net::connect_websocket("127.0.0.1", server_->http_port, evil);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("403"), std::string::npos) << refused.message();
  EXPECT_EQ(refused.code(), core::ErrorCode::kPermissionDenied) << refused.message();
  net::SessionOptions local;
  local.origin = "http://localhost:5173";
  EXPECT_TRUE(net::connect_websocket("127.0.0.1", server_->http_port, local));
}

// ---------------------------------------------------------------------------------------------

class AuthServer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto secret_file = test::temp_dir("auth-secret") / "secret";
    std::ofstream(secret_file) << kSecret << "\n";
    server_ = ServerProcess::start("auth", {"--secret-file", secret_file.string()}).release();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(server_ && server_->http_port) << (server_ ? server_->log() : "no server"); }

  static std::string token(const std::string& room, uint32_t grants, int64_t nbf_offset = 0, int64_t exp_offset = 600) {
    const int64_t now = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    protocol::TokenClaims c;
    c.identity = "tester";
    c.room = room;
    c.grants = grants;
    c.issued_at = now;
    c.not_before = now + nbf_offset;
    c.expires = now + exp_offset;
    return protocol::issue_token(c, kSecret);
  }
  static ServerProcess* server_;
};
ServerProcess* AuthServer::server_ = nullptr;

constexpr uint32_t kBoth = protocol::kGrantPublish | protocol::kGrantSubscribe;

TEST_F(AuthServer, ValidTokensWorkOnBothTransports) {
  net::SessionOptions o;
  o.token = token("a", kBoth);
  auto ws = net::connect_websocket("127.0.0.1", server_->http_port, o);
  ASSERT_TRUE(ws) << ws.message();
  auto w = join(**ws, "a", true);
  ASSERT_TRUE(w && w->has_welcome());
  EXPECT_EQ(w->welcome().participants(0).identity(), "tester");
  auto g = net::connect_grpc("127.0.0.1", server_->grpc_port, o);
  ASSERT_TRUE(g) << g.message();
  ASSERT_TRUE(join(**g, "a", false)->has_welcome());
}

TEST_F(AuthServer, HandshakeRefusesBadTokens) {
  std::string altered = token("a", kBoth);
  altered[altered.find('.') + 3] ^= 1;
  const std::string good = token("a", kBoth);
  const std::string payload = good.substr(good.find('.') + 1, good.rfind('.') - good.find('.') - 1);
  const std::string none = protocol::base64url_encode(R"({"alg":"none"})") + "." + payload + ".";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "missing"},
      {token("a", kBoth, 0, -3600), "expired"},
      {token("a", kBoth, 3600, 7200), "not valid for another"},
      {altered, ""},
      {none, "'none' refused"},
      {"not-a-token", "three"},
  };
  for (const auto& [t, why] : cases) {
    net::SessionOptions o;
    o.token = t;
    auto ws = net::connect_websocket("127.0.0.1", server_->http_port, o);
    ASSERT_FALSE(ws) << "accepted: " << why;
    EXPECT_NE(ws.message().find("401"), std::string::npos) << ws.message();
    EXPECT_EQ(ws.code(), core::ErrorCode::kUnauthenticated) << ws.message();
    EXPECT_NE(ws.message().find(why), std::string::npos) << ws.message();
    // The same token on a gRPC call: UNAUTHENTICATED (16).
    auto g = net::connect_grpc("127.0.0.1", server_->grpc_port, o);
    ASSERT_TRUE(g) << g.message();
    EXPECT_FALSE((*g)->receive(5s));
    EXPECT_TRUE((*g)->closed());
    EXPECT_NE((*g)->close_reason().find("status 16"), std::string::npos) << (*g)->close_reason();
  }
  EXPECT_GE(metric(server_->http_port, "splatcast_auth_refusals_total"), 12.0);
}

TEST_F(AuthServer, RoomAndGrantsAreEnforced) {
  net::SessionOptions o;
  o.token = token("a", protocol::kGrantSubscribe);
  auto ws = net::connect_websocket("127.0.0.1", server_->http_port, o);
  ASSERT_TRUE(ws) << ws.message();
  auto wrong_room = join(**ws, "b", false);
  ASSERT_TRUE(wrong_room && wrong_room->has_error());
  EXPECT_EQ(wrong_room->error().code(), proto::ERROR_PERMISSION_DENIED);
  auto no_grant = join(**ws, "a", true);
  ASSERT_TRUE(no_grant && no_grant->has_error());
  EXPECT_EQ(no_grant->error().code(), proto::ERROR_PERMISSION_DENIED);
  EXPECT_NE(no_grant->error().message().find("no publish grant"), std::string::npos);
  ASSERT_TRUE(join(**ws, "a", false)->has_welcome());  // what the token does allow still works

  proto::Join j;
  j.set_room("a");
  j.set_avatar_id(content_id());
  auto pub = net::GrpcPublisher::open("127.0.0.1", server_->grpc_port, o.token, j);
  ASSERT_TRUE(pub) << pub.message();
  auto summary = (*pub)->finish();
  ASSERT_FALSE(summary);
  EXPECT_NE(summary.message().find("status 7"), std::string::npos) << summary.message();
  EXPECT_NE(summary.message().find("no publish grant"), std::string::npos) << summary.message();
}

// ---------------------------------------------------------------------------------------------

TEST(SlowSubscriber, IsDisconnectedWhileOthersKeepReceiving) {
  auto server = ServerProcess::start("slow", {"--ws-send-buffer", "4096", "--slow-timeout-ms", "500", "--rate", "5000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto good = net::connect_websocket("127.0.0.1", server->http_port, {});
  net::SessionOptions small;
  small.receive_buffer_bytes = 4096;
  auto slow = net::connect_websocket("127.0.0.1", server->http_port, small);
  auto pub = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(good && slow && pub);
  ASSERT_TRUE(join(**good, "slow", false)->has_welcome());
  ASSERT_TRUE(join(**slow, "slow", false)->has_welcome());
  (*slow)->set_reading(false);
  ASSERT_TRUE(join(**pub, "slow", true)->has_welcome());
  const double rss_before = metric(server->http_port, "process_resident_memory_bytes");

  constexpr uint64_t kFrames = 3000;
  std::vector<proto::PoseFrame> got;
  std::thread reader([&] {
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < until && (got.empty() || got.back().sequence() < kFrames)) {
      auto m = (*good)->receive(100ms);
      if (m && m->has_frame()) got.push_back(m->frame());
    }
  });
  for (uint64_t s = 1; s <= kFrames; ++s) {
    ASSERT_TRUE(send_frame(**pub, s));
    std::this_thread::sleep_for(1ms);
  }
  reader.join();
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().sequence(), kFrames);
  // Every frame the good viewer missed was replaced by a newer one (latest-wins), and counted.
  EXPECT_LE(kFrames - got.size(), static_cast<uint64_t>(metric(server->http_port, "splatcast_frames_dropped_total")));
  for (size_t i = 1; i < got.size(); ++i) EXPECT_GT(got[i].sequence(), got[i - 1].sequence());
  EXPECT_GE(metric(server->http_port, "splatcast_slow_disconnects_total"), 1.0) << server->log();
  EXPECT_EQ(metric(server->http_port, "splatcast_participants"), 2.0);
  const double rss_after = metric(server->http_port, "process_resident_memory_bytes");
  EXPECT_LT(rss_after - rss_before, 32e6);

  // Once it reads again it finds the connection closed, with the reason if it got through.
  const uint64_t bytes_paused = (*slow)->bytes_received();
  (*slow)->set_reading(true);
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  std::optional<proto::ServerMessage> last;
  while (!(*slow)->closed() && std::chrono::steady_clock::now() < deadline) {
    if (auto m = (*slow)->receive(100ms)) last = m;
  }
  EXPECT_TRUE((*slow)->closed()) << bytes_paused << " " << (*slow)->bytes_received();
  EXPECT_NE(server->log().find("not reading"), std::string::npos);
}

// Messages due together go out as one batch to a client that accepts batches, in order and
// complete (latest-wins per stream as ever); a client that does not ask never gets one.
namespace {

// `n` publish-only connections in `room`, joined raw — without the network client's
// accept_batches, so that only the viewer under test can be sent a batch (a publisher's own control
// messages, due together, would be one and count as the viewer's).
void raw_publishers(ServerProcess& server, const std::string& room, int n, std::vector<std::unique_ptr<net::SessionClient>>& out) {
  for (int p = 0; p < n; ++p) {
    auto c = net::connect_websocket("127.0.0.1", server.http_port, {});
    ASSERT_TRUE(c);
    proto::ClientMessage j;
    j.mutable_join()->set_room(room);
    j.mutable_join()->set_avatar_id(content_id());
    j.mutable_join()->set_no_subscribe(true);
    ASSERT_TRUE((*c)->send_raw(j.SerializeAsString()).ok());
    ASSERT_TRUE(net::receive_until(**c, proto::ServerMessage::kWelcome, 10s));
    out.push_back(std::move(*c));
  }
}

// A viewer joined to `room` as the network client joins (taking batches), and `n` raw publishers
// there; on a failure `out` is left short (the caller checks).
struct Audience {
  std::unique_ptr<net::SessionClient> viewer;
  std::vector<std::unique_ptr<net::SessionClient>> pubs;
};
void viewer_and_publishers(ServerProcess& server, const std::string& room, int n, Audience& out) {
  auto viewer = net::connect_websocket("127.0.0.1", server.http_port, {});
  ASSERT_TRUE(viewer);
  ASSERT_TRUE(join(**viewer, room, false)->has_welcome());
  out.viewer = std::move(*viewer);
  raw_publishers(server, room, n, out.pubs);
}

// Every one of `streams` streams has delivered its frame `last`.
bool newest_arrived(const std::map<uint32_t, std::vector<uint64_t>>& by_stream, size_t streams, uint64_t last) {
  if (by_stream.size() < streams) return false;
  for (const auto& [stream, seqs] : by_stream) {
    if (seqs.back() != last) return false;
  }
  return true;
}

// One viewer behind three publishers whose frames back up while it does not read; true when every
// stream's newest frame arrives, each stream's in increasing order. `accept` chooses the join.
void backed_up_viewer(ServerProcess& server, bool accept) {
  net::SessionOptions small;
  small.receive_buffer_bytes = 4096;
  auto viewer = net::connect_websocket("127.0.0.1", server.http_port, small);
  ASSERT_TRUE(viewer);
  if (accept) {
    ASSERT_TRUE(join(**viewer, "batches", false)->has_welcome());  // this client's joins accept batches
  } else {
    proto::ClientMessage j;  // a join as a client from before batches sends it
    j.mutable_join()->set_room("batches");
    ASSERT_TRUE((*viewer)->send_raw(j.SerializeAsString()).ok());
    ASSERT_TRUE(net::receive_until(**viewer, proto::ServerMessage::kWelcome, 10s));
  }
  std::vector<std::unique_ptr<net::SessionClient>> pubs;
  raw_publishers(server, "batches", 3, pubs);
  if (pubs.size() != 3) return;
  (*viewer)->set_reading(false);  // the server's writes back up: several messages become due at once
  constexpr uint64_t kFrames = 200;
  for (uint64_t s = 1; s <= kFrames; ++s) {
    for (auto& p : pubs) ASSERT_TRUE(send_frame(*p, s));
    std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(200ms);
  (*viewer)->set_reading(true);
  std::map<uint32_t, std::vector<uint64_t>> by_stream;
  auto done = [&] { return newest_arrived(by_stream, 3, kFrames); };
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!done() && std::chrono::steady_clock::now() < deadline) {
    auto m = (*viewer)->receive(100ms);
    if (m && m->has_frame()) by_stream[m->frame().stream_id()].push_back(m->frame().sequence());
  }
  ASSERT_TRUE(done()) << "every stream's newest frame arrives\n" << server.log();
  for (const auto& [stream, seqs] : by_stream) {
    for (size_t i = 1; i < seqs.size(); ++i) EXPECT_GT(seqs[i], seqs[i - 1]) << "stream " << stream;
  }
}

// A Python WebSocket client (Debian's python3-websocket) run as `script URL JOIN-HEX [args]`, its
// standard output read line by line: the tests' third-party reader of the server's frames.
class PythonClient {
 public:
  PythonClient(const std::filesystem::path& script, uint16_t http_port, const proto::ClientMessage& join, const std::string& args = "") {
    std::string join_hex;
    for (unsigned char ch : join.SerializeAsString()) join_hex += fmt::format("{:02x}", ch);
    const std::string command = fmt::format("/usr/bin/python3 {} ws://127.0.0.1:{}/v1/session {} {}", script.string(),
                                            http_port, join_hex, args);
    pipe_ = popen(command.c_str(), "r");
  }
  ~PythonClient() {
    if (pipe_) pclose(pipe_);
  }
  PythonClient(const PythonClient&) = delete;
  PythonClient& operator=(const PythonClient&) = delete;

  bool started() const { return pipe_ != nullptr; }
  /// The next line, without its newline; false at the end of the output.
  bool read_line(std::string& line) {
    line.clear();
    while (fgets(buffer_, sizeof buffer_, pipe_)) {
      line += buffer_;
      if (!line.empty() && line.back() == '\n') {
        line.pop_back();
        return true;
      }
    }
    return !line.empty();
  }
  /// Waits for the script to end: its exit status (0: it succeeded).
  int finish() {
    const int status = pclose(pipe_);
    pipe_ = nullptr;
    return status;
  }

 private:
  FILE* pipe_ = nullptr;
  char buffer_[1 << 16];
};

// The bytes of a line of hex digits (what the Python scripts print for each message).
std::string bytes_of_hex(const std::string& hex) {
  std::string bytes;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) bytes += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
  return bytes;
}

}  // namespace

// Messages due together go out as one batch to a client that accepts batches, in order and
// complete (latest-wins per stream as ever); a client that does not ask never gets one.
TEST(Batches, DueMessagesCoalesceInOrderForClientsThatAcceptThem) {
  // The viewer stops reading while 600 frames are sent: on a loaded machine that can pass the
  // 2-second slow-consumer timeout, which is not what this test is about.
  auto server = ServerProcess::start("batches", {"--ws-send-buffer", "4096", "--rate", "5000", "--slow-timeout-ms", "60000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  backed_up_viewer(*server, true);
  // (through the ring, the default, where the kernel gives one)
  EXPECT_TRUE(server->log_contains("WebSocket frames go out in one io_uring submission per I/O thread") ||
              server->log_contains("io_uring is not available here"));
  const double batched = metric(server->http_port, "splatcast_batched_writes_total");
  EXPECT_GT(batched, 0) << "the viewer that accepts batches got some";
  EXPECT_GE(metric(server->http_port, "splatcast_batched_messages_total"), 2 * batched);

  // This one also writes each frame with its own sendmsg (--no-send-ring), the path a kernel
  // without io_uring takes: the backed-up viewer's frames still arrive, complete and in order.
  auto plain = ServerProcess::start("batches-plain", {"--ws-send-buffer", "4096", "--rate", "5000", "--slow-timeout-ms", "60000",
                                                      "--no-send-ring"});
  ASSERT_TRUE(plain && plain->http_port) << plain->log();
  EXPECT_TRUE(plain->log_contains("WebSocket frames go out with one sendmsg each"));
  backed_up_viewer(*plain, false);
  EXPECT_EQ(metric(plain->http_port, "splatcast_batched_writes_total"), 0.0) << "a client that did not ask got a batch";
}

// --coalesce-ms: a viewer that takes batches gets at most one write per window, carrying every
// stream's newest frame; three publishers at 100 Hz reach it in far fewer writes than frames, each
// stream complete to its last frame and in order.
TEST(Batches, ACoalescingWindowSendsSeveralStreamsInOneWrite) {
  auto server = ServerProcess::start("coalesce", {"--coalesce-ms", "30", "--rate", "5000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Audience a;
  viewer_and_publishers(*server, "coalesce", 3, a);
  ASSERT_TRUE(a.viewer && a.pubs.size() == 3u);
  const double writes_before = metric(server->http_port, "splatcast_batched_writes_total");
  const double batched_before = metric(server->http_port, "splatcast_batched_messages_total");
  const double out_before = metric(server->http_port, "splatcast_frames_out_total");
  constexpr uint64_t kFrames = 100;
  std::map<uint32_t, std::vector<uint64_t>> by_stream;
  const auto t0 = std::chrono::steady_clock::now();
  for (uint64_t s = 1; s <= kFrames; ++s) {
    for (auto& p : a.pubs) ASSERT_TRUE(send_frame(*p, s));
    const auto due = t0 + std::chrono::milliseconds(10 * s);
    while (std::chrono::steady_clock::now() < due) {
      auto m = a.viewer->receive(2ms);
      if (m && m->has_frame()) by_stream[m->frame().stream_id()].push_back(m->frame().sequence());
    }
  }
  auto done = [&] { return newest_arrived(by_stream, 3, kFrames); };
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!done() && std::chrono::steady_clock::now() < deadline) {
    auto m = a.viewer->receive(100ms);
    if (m && m->has_frame()) by_stream[m->frame().stream_id()].push_back(m->frame().sequence());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(done()) << "every stream's newest frame arrives\n" << server->log();
  for (const auto& [stream, seqs] : by_stream) {
    for (size_t i = 1; i < seqs.size(); ++i) EXPECT_GT(seqs[i], seqs[i - 1]) << "stream " << stream;
  }
  const double frames = metric(server->http_port, "splatcast_frames_out_total") - out_before;
  const double batches = metric(server->http_port, "splatcast_batched_writes_total") - writes_before;
  const double in_batches = metric(server->http_port, "splatcast_batched_messages_total") - batched_before;
  // The viewer's writes: its batches, plus the frames that went alone.
  const double writes = batches + std::max(0.0, frames - in_batches);
  EXPECT_LE(writes, seconds / 0.030 + 5) << frames << " frames in " << seconds << " s";
  EXPECT_GE(frames, 3 * seconds / 0.030 * 0.5) << "each write carries the streams' newest frames";
  EXPECT_GT(in_batches, 0.6 * frames);
}

// --fanout-window-ms: the I/O thread gathers what the fan-out hands it for the window (one timer
// per thread), then writes each viewer what is due in one write. Three publishers at 60 Hz, a third
// of a period apart: without the window every frame goes alone; with an 8 ms window most go two
// or three to a write — every stream complete to its last frame, in order (the window is shorter
// than a frame period, so latest-wins replaces next to nothing).
TEST(Batches, AFanOutWindowPerThreadGathersStaggeredStreamsIntoOneWrite) {
  struct Seen {
    double frames = 0, in_batches = 0, dropped = 0;
    bool complete = false, ordered = true;
    size_t received = 0;
  };
  auto run = [](const std::vector<std::string>& flags) {
    Seen seen;
    auto server = ServerProcess::start("fanout-window", flags);
    EXPECT_TRUE(server && server->http_port);
    if (!server || !server->http_port) return seen;
    Audience a;
    viewer_and_publishers(*server, "window", 3, a);
    EXPECT_TRUE(a.viewer && a.pubs.size() == 3u);
    if (!a.viewer || a.pubs.size() != 3) return seen;
    const double batched_before = metric(server->http_port, "splatcast_batched_messages_total");
    const double out_before = metric(server->http_port, "splatcast_frames_out_total");
    constexpr uint64_t kFrames = 60;
    std::map<uint32_t, std::vector<uint64_t>> by_stream;
    auto take = [&](std::chrono::milliseconds wait) {
      auto m = a.viewer->receive(wait);
      if (m && m->has_frame()) by_stream[m->frame().stream_id()].push_back(m->frame().sequence());
    };
    const auto t0 = std::chrono::steady_clock::now();
    for (uint64_t s = 1; s <= kFrames; ++s) {
      for (size_t p = 0; p < 3; ++p) {
        const auto due = t0 + std::chrono::microseconds(16667 * (s - 1) + 5556 * p);
        while (std::chrono::steady_clock::now() < due) take(1ms);
        EXPECT_TRUE(send_frame(*a.pubs[p], s));
      }
    }
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (!newest_arrived(by_stream, 3, kFrames) && std::chrono::steady_clock::now() < deadline) take(100ms);
    seen.complete = newest_arrived(by_stream, 3, kFrames);
    for (const auto& [stream, seqs] : by_stream) {
      seen.received += seqs.size();
      for (size_t i = 1; i < seqs.size(); ++i) seen.ordered = seen.ordered && seqs[i] > seqs[i - 1];
    }
    seen.frames = metric(server->http_port, "splatcast_frames_out_total") - out_before;
    seen.in_batches = metric(server->http_port, "splatcast_batched_messages_total") - batched_before;
    seen.dropped = metric(server->http_port, "splatcast_frames_dropped_total");
    return seen;
  };
  const Seen window = run({"--fanout-window-ms", "8"});
  const Seen none = run({});
  std::printf("3 staggered streams, 180 frames: with an 8 ms window %g of %g frames in batches (%g replaced); without %g of %g\n",
              window.in_batches, window.frames, window.dropped, none.in_batches, none.frames);
  EXPECT_TRUE(window.complete) << "every stream's newest frame arrives";
  EXPECT_TRUE(window.ordered);
  EXPECT_GE(window.received, 170u) << "a window shorter than the frame period replaces next to nothing";
  EXPECT_GT(window.in_batches, 0.6 * window.frames) << "the window gathers the streams into shared writes";
  EXPECT_TRUE(none.complete);
  EXPECT_LT(none.in_batches, 0.3 * none.frames) << "without it, frames a third of a period apart go alone";
}

// The window replaces nothing by itself: a stream's next frame that comes while its older one only
// waits for the window is queued behind it, and the viewer is written both at once. A publisher
// sends pairs of frames 3 ms apart into a 20 ms window: every frame arrives, none is dropped.
TEST(Batches, AFanOutWindowKeepsAStreamsOlderFrameThatOnlyWaitsForIt) {
  auto server = ServerProcess::start("window-pairs", {"--fanout-window-ms", "20", "--rate", "5000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  Audience a;
  viewer_and_publishers(*server, "pairs", 1, a);
  ASSERT_TRUE(a.viewer && a.pubs.size() == 1u);
  constexpr uint64_t kPairs = 20;
  std::vector<uint64_t> got;
  auto take = [&](std::chrono::milliseconds wait) {
    auto m = a.viewer->receive(wait);
    if (m && m->has_frame()) got.push_back(m->frame().sequence());
  };
  for (uint64_t k = 0; k < kPairs; ++k) {
    ASSERT_TRUE(send_frame(*a.pubs.front(), 2 * k + 1));
    std::this_thread::sleep_for(3ms);
    ASSERT_TRUE(send_frame(*a.pubs.front(), 2 * k + 2));
    const auto until = std::chrono::steady_clock::now() + 60ms;
    while (std::chrono::steady_clock::now() < until) take(5ms);
  }
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while ((got.empty() || got.back() < 2 * kPairs) && std::chrono::steady_clock::now() < deadline) take(50ms);
  std::vector<uint64_t> all(2 * kPairs);
  std::iota(all.begin(), all.end(), 1);
  EXPECT_EQ(got, all) << "every frame, in order";
  EXPECT_EQ(metric(server->http_port, "splatcast_frames_dropped_total"), 0.0);
}

// A third WebSocket implementation reads the data frames the server frames itself (ws_wire.h):
// Python's websocket-client (Debian's python3-websocket), which checks every header it parses. It
// joins taking batches and stops reading for a second while three publishers send, so that writes
// wait for its socket and become batches; each message it got is decoded here: the Welcome first,
// then every stream's frames in order to the last, the poses as sent.
TEST(ThirdPartyClients, PythonsWebsocketClientReadsEveryFrameTheServerWrites) {
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import websocket' 2>/dev/null"), 0)
      << "python3-websocket is missing (deploy/install-deps.sh installs it)";
  auto server = ServerProcess::start("pyclient", {"--ws-send-buffer", "4096", "--rate", "5000", "--slow-timeout-ms", "60000"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  const auto dir = test::temp_dir("pyclient");
  const auto script = dir / "read.py";
  {
    std::ofstream f(script);
    f << R"(import socket, sys, time, websocket
url, join, pause = sys.argv[1], bytes.fromhex(sys.argv[2]), float(sys.argv[3])
ws = websocket.create_connection(url, timeout=20, suppress_origin=True,
                                 sockopt=((socket.SOL_SOCKET, socket.SO_RCVBUF, 4096),))
ws.send_binary(join)
print("joined", flush=True)
time.sleep(pause)
ws.settimeout(3)
while True:
    try:
        opcode, data = ws.recv_data()
    except websocket.WebSocketTimeoutException:
        break
    if opcode != websocket.ABNF.OPCODE_BINARY:
        sys.exit("opcode %d" % opcode)
    print(data.hex(), flush=True)
ws.close()
)";
  }
  proto::ClientMessage j;
  j.mutable_join()->set_room("py");
  j.mutable_join()->set_accept_batches(true);
  PythonClient python(script, server->http_port, j, "1.0");
  ASSERT_TRUE(python.started());
  std::vector<std::string> lines;
  std::string line;
  ASSERT_TRUE(python.read_line(line) && line == "joined") << line;
  std::vector<std::unique_ptr<net::SessionClient>> pubs;
  raw_publishers(*server, "py", 3, pubs);
  ASSERT_EQ(pubs.size(), 3u);
  constexpr uint64_t kFrames = 200;
  for (uint64_t s = 1; s <= kFrames; ++s) {
    for (auto& p : pubs) ASSERT_TRUE(send_frame(*p, s));
    std::this_thread::sleep_for(1ms);
  }
  while (python.read_line(line)) lines.push_back(line);
  ASSERT_EQ(python.finish(), 0) << "the Python client failed; its last line: " << (lines.empty() ? "" : lines.back());

  std::vector<proto::ServerMessage> messages;
  size_t batches = 0, long_headers = 0;
  for (const auto& l : lines) {
    const std::string bytes = bytes_of_hex(l);
    if (bytes.size() >= 126) ++long_headers;
    proto::ServerMessage m;
    ASSERT_TRUE(m.ParseFromString(bytes)) << "a message the Python client read does not decode";
    if (m.has_batch()) {
      ++batches;
      for (const auto& inner : m.batch().messages()) messages.push_back(inner);
    } else {
      messages.push_back(m);
    }
  }
  ASSERT_FALSE(messages.empty());
  EXPECT_TRUE(messages.front().has_welcome());
  std::map<uint32_t, std::vector<uint64_t>> by_stream;
  for (const auto& m : messages) {
    if (!m.has_frame()) continue;
    by_stream[m.frame().stream_id()].push_back(m.frame().sequence());
    EXPECT_EQ(m.frame().pose(), make_frame(m.frame().sequence()).pose()) << "stream " << m.frame().stream_id();
  }
  EXPECT_TRUE(newest_arrived(by_stream, 3, kFrames)) << lines.size() << " messages read";
  for (const auto& [stream, seqs] : by_stream) {
    for (size_t i = 1; i < seqs.size(); ++i) EXPECT_GT(seqs[i], seqs[i - 1]) << "stream " << stream;
  }
  EXPECT_GT(batches, 0u) << "writes that waited for the socket went out as batches";
  EXPECT_GT(long_headers, 0u) << "messages of 126 bytes or more (a 16-bit length) were read";
  std::filesystem::remove_all(dir);
}

// The read checks (WebSocket pings "sc:<sequence>") go out in the same write as the frames before
// them, framed by the session itself (ws_session.cpp): Python's websocket-client reads them between
// the frames, answers each, and every frame still decodes, in order; the server counts the checks,
// and a viewer that takes a 60 Hz stream has almost none sent in a write of their own.
TEST(ThirdPartyClients, PythonsWebsocketClientAnswersTheReadChecksThatRideInTheFrameWrites) {
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import websocket' 2>/dev/null"), 0)
      << "python3-websocket is missing (deploy/install-deps.sh installs it)";
  // A slow timeout of 800 ms: a check every 200 ms.
  auto server = ServerProcess::start("pyping", {"--slow-timeout-ms", "800"});
  ASSERT_TRUE(server && server->http_port) << server->log();
  const auto dir = test::temp_dir("pyping");
  const auto script = dir / "read.py";
  {
    std::ofstream f(script);
    f << R"(import sys, websocket
url, join = sys.argv[1], bytes.fromhex(sys.argv[2])
ws = websocket.create_connection(url, timeout=20, suppress_origin=True)
ws.send_binary(join)
print("joined", flush=True)
ws.settimeout(1.5)
while True:
    try:
        opcode, data = ws.recv_data(control_frame=True)  # pings are answered by the library, and shown
    except websocket.WebSocketTimeoutException:
        break
    if opcode == websocket.ABNF.OPCODE_PING:
        print("ping " + data.decode(), flush=True)
    elif opcode == websocket.ABNF.OPCODE_BINARY:
        print(data.hex(), flush=True)
    else:
        sys.exit("opcode %d" % opcode)
ws.close()
)";
  }
  proto::ClientMessage j;
  j.mutable_join()->set_room("pyping");
  PythonClient python(script, server->http_port, j);
  ASSERT_TRUE(python.started());
  std::vector<std::string> lines;
  std::string line;
  ASSERT_TRUE(python.read_line(line) && line == "joined") << line;
  std::vector<std::unique_ptr<net::SessionClient>> pubs;
  raw_publishers(*server, "pyping", 1, pubs);
  ASSERT_EQ(pubs.size(), 1u);
  constexpr uint64_t kFrames = 150;  // 2.5 s at 60 Hz
  auto next = std::chrono::steady_clock::now();
  for (uint64_t s = 1; s <= kFrames; ++s) {
    ASSERT_TRUE(send_frame(*pubs.front(), s));
    next += std::chrono::microseconds(16667);
    std::this_thread::sleep_until(next);
  }
  while (python.read_line(line)) lines.push_back(line);
  ASSERT_EQ(python.finish(), 0) << "the Python client failed; its last line: " << (lines.empty() ? "" : lines.back());

  size_t pings = 0;
  std::vector<uint64_t> sequences;
  for (const auto& l : lines) {
    if (l.rfind("ping ", 0) == 0) {
      EXPECT_EQ(l.substr(5, 3), "sc:") << l;
      ++pings;
      continue;
    }
    const std::string bytes = bytes_of_hex(l);
    proto::ServerMessage m;
    ASSERT_TRUE(m.ParseFromString(bytes)) << "a message the Python client read does not decode";
    if (m.has_frame()) {
      sequences.push_back(m.frame().sequence());
      EXPECT_EQ(m.frame().pose(), make_frame(m.frame().sequence()).pose());
    }
    EXPECT_FALSE(m.has_disconnect()) << m.disconnect().message();
  }
  ASSERT_FALSE(sequences.empty());
  for (size_t i = 1; i < sequences.size(); ++i) EXPECT_GT(sequences[i], sequences[i - 1]);
  EXPECT_EQ(sequences.back(), kFrames) << "the last frame arrived";
  EXPECT_GE(sequences.size(), kFrames * 9 / 10) << "a viewer that keeps up gets (nearly) every frame";
  EXPECT_GE(pings, 5u) << "a check every 200 ms for 2.5 s";
  const double checks = metric(server->http_port, "splatcast_read_checks_total");
  const double alone = metric(server->http_port, "splatcast_read_checks_alone_total");
  EXPECT_GE(checks, static_cast<double>(pings));
  EXPECT_LE(alone * 4, checks) << "the checks of a streaming viewer ride in its frame writes";
  EXPECT_EQ(metric(server->http_port, "splatcast_slow_disconnects_total"), 0.0);
  std::printf("Python client: %zu frames, %zu read checks read and answered; the server sent %g checks, %g of them alone\n",
              sequences.size(), pings, checks, alone);
  std::filesystem::remove_all(dir);
}

TEST(DemoRoom, SeveralAvatarsPlaySideBySideAndBadNamesAreRefused) {
  // Two distinct avatars (the small demo, and the same under another name: other bytes), each
  // with its own motion: --demo-avatars and --demo-motion's AVATAR=MOTION items.
  const auto dir = test::temp_dir("demo-room");
  std::filesystem::create_directories(dir / "avatars");
  ASSERT_TRUE(core::write_file_atomic(dir / "avatars" / "first.sca", test::small_demo_bytes(), "avatar"));
  core::ModelData second = test::small_demo();
  second.name = "second avatar";
  const auto second_bytes = core::serialize_model(second);
  ASSERT_TRUE(second_bytes) << second_bytes.message();
  ASSERT_TRUE(core::write_file_atomic(dir / "avatars" / "second.sca", *second_bytes, "avatar"));
  auto start = [&](const std::string& tag, std::vector<std::string> extra) {
    std::vector<std::string> argv = {SPLATCAST_SERVER_BIN, "--avatars", (dir / "avatars").string(), "--http-port", "0", "--grpc-port", "0",
                                     "--port-file", (dir / (tag + ".json")).string(), "--web-root", dir.string(), "--demo-room", "demo"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return test::ChildProcess::start(argv, dir / (tag + ".log"));
  };
  auto server = start("two", {"--demo-avatars", "first,second", "--demo-motion", "walk,second=squat"});
  std::optional<uint16_t> port;
  for (int i = 0; i < 3000 && !port; ++i) {
    std::ifstream in(dir / "two.json");
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_object()) port = j["http_port"].get<uint16_t>();
    if (!port) std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(port) << server->log();
  auto viewer = net::connect_websocket("127.0.0.1", *port, {});
  ASSERT_TRUE(viewer) << viewer.message();
  auto w = join(**viewer, "demo", false);
  ASSERT_TRUE(w && w->has_welcome()) << server->log();
  std::map<uint32_t, std::string> avatar_of_stream;  // stream id → content id
  for (const auto& p : w->welcome().participants()) {
    if (p.stream_id()) avatar_of_stream[p.stream_id()] = p.avatar().content_id();
  }
  ASSERT_EQ(avatar_of_stream.size(), 2u) << server->log();
  std::map<std::string, std::vector<float>> xs;  // content id → root x of its frames
  for (const auto& f : frames(**viewer, 60)) xs[avatar_of_stream[f.stream_id()]].push_back(root_x(f));
  const std::string second_id = core::Sha256::hex(*second_bytes);
  ASSERT_EQ(xs.size(), 2u);
  ASSERT_TRUE(xs.count(content_id()) && xs.count(second_id));
  // Side by side, 1.2 m apart around x = 0: the first on the left, the second on the right.
  for (float x : xs[content_id()]) EXPECT_LT(x, -0.2f);
  for (float x : xs[second_id]) EXPECT_GT(x, 0.2f);
  EXPECT_TRUE(server->log_contains("avatar 'second' playing 'squat'"));
  EXPECT_EQ(server->terminate(10s), 0);

  // A name that is not an avatar, and a motion for an avatar that does not play: the server says
  // which and does not start.
  auto bad = start("bad", {"--demo-avatars", "first,nobody"});
  EXPECT_EQ(bad->wait(30s), 1);
  EXPECT_NE(bad->log().find("no avatar 'nobody'"), std::string::npos) << bad->log();
  auto stray = start("stray", {"--demo-motion", "walk,second=squat"});
  EXPECT_EQ(stray->wait(30s), 1);
  EXPECT_NE(stray->log().find("'second' is not a demo avatar"), std::string::npos) << stray->log();
}

TEST(Shutdown, SigtermTellsClientsAndExitsCleanly) {
  auto server = ServerProcess::start("sigterm", {});
  ASSERT_TRUE(server && server->http_port) << server->log();
  auto ws = net::connect_websocket("127.0.0.1", server->http_port, {});
  auto g = net::connect_grpc("127.0.0.1", server->grpc_port, {});
  ASSERT_TRUE(ws && g);
  ASSERT_TRUE(join(**ws, "room", true)->has_welcome());
  ASSERT_TRUE(join(**g, "room", false)->has_welcome());
  const auto t0 = std::chrono::steady_clock::now();
  const int status = server->terminate(10s);
  EXPECT_EQ(status, 0) << server->log();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 6s);
  for (auto* c : {ws->get(), g->get()}) {
    auto d = net::receive_until(*c, proto::ServerMessage::kDisconnect, 5s);
    ASSERT_TRUE(d);
    EXPECT_EQ(d->disconnect().reason(), proto::DISCONNECT_SHUTTING_DOWN);
  }
  EXPECT_NE(server->log().find("draining"), std::string::npos);
}

}  // namespace
}  // namespace splatcast
