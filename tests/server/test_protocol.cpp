// The protocol rules, tokens, outboxes and the room hub, without a network.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <limits>

#include "core/test_support.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/server/demo_publisher.h"
#include "splatcast/server/hub.h"
#include "splatcast/server/http_server.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/token.h"

#include "server/counting_new.h"

namespace splatcast::server {
namespace {

constexpr char kSecret[] = "a-test-secret-of-32-bytes-length";

std::string hex(const std::array<uint8_t, 32>& d) {
  std::string s;
  for (uint8_t b : d) s += fmt::format("{:02x}", b);
  return s;
}

TEST(Token, HmacMatchesRfc4231) {
  // RFC 4231 test case 2.
  EXPECT_EQ(hex(hmac_sha256("Jefe", "what do ya want for nothing?")),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  // Test case 6: a key longer than the block.
  EXPECT_EQ(hex(hmac_sha256(std::string(131, '\xaa'), "Test Using Larger Than Block-Size Key - Hash Key First")),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
}

TEST(Token, Base64UrlRoundTrips) {
  for (const std::string& s : std::vector<std::string>{"", "f", "fo", "foo", "foob", "fooba", "foobar", std::string("\xff\xfe\x00\x01", 4)}) {
    auto back = base64url_decode(base64url_encode(s));
    ASSERT_TRUE(back) << back.message();
    EXPECT_EQ(*back, s);
  }
  EXPECT_EQ(base64url_encode("\xfb\xff"), "-_8");
  EXPECT_FALSE(base64url_decode("ab+c"));
  EXPECT_FALSE(base64url_decode("abcde"));
}

TokenClaims claims(int64_t now) {
  TokenClaims c;
  c.identity = "alice";
  c.room = "lobby";
  c.grants = kGrantPublish | kGrantSubscribe;
  c.issued_at = now;
  c.not_before = now;
  c.expires = now + 600;
  return c;
}

TEST(Token, VerifiesAndRefuses) {
  const int64_t now = 1'800'000'000;
  const std::string token = issue_token(claims(now), kSecret);
  auto ok = verify_token(token, kSecret, now + 10);
  ASSERT_TRUE(ok) << ok.message();
  EXPECT_EQ(ok->identity, "alice");
  EXPECT_EQ(ok->room, "lobby");
  EXPECT_EQ(ok->grants, kGrantPublish | kGrantSubscribe);

  auto expired = verify_token(token, kSecret, now + 600 + kTokenLeewaySeconds + 1);
  ASSERT_FALSE(expired);
  EXPECT_NE(expired.message().find("expired"), std::string::npos);

  auto c = claims(now);
  c.not_before = now + 3600;
  auto early = verify_token(issue_token(c, kSecret), kSecret, now);
  ASSERT_FALSE(early);
  EXPECT_NE(early.message().find("not valid for another"), std::string::npos);

  auto wrong_key = verify_token(token, "another-secret-of-some-length", now);
  ASSERT_FALSE(wrong_key);
  EXPECT_NE(wrong_key.message().find("signature"), std::string::npos);

  // One payload character changed: the signature no longer matches.
  std::string altered = token;
  altered[token.find('.') + 5] = altered[token.find('.') + 5] == 'A' ? 'B' : 'A';
  EXPECT_FALSE(verify_token(altered, kSecret, now));

  // alg=none with the signature dropped, and with the original signature kept.
  const std::string payload = token.substr(token.find('.') + 1, token.rfind('.') - token.find('.') - 1);
  const std::string none = base64url_encode(R"({"alg":"none","typ":"JWT"})") + "." + payload + ".";
  auto refused = verify_token(none, kSecret, now);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("'none' refused"), std::string::npos);
  EXPECT_FALSE(verify_token(none + token.substr(token.rfind('.') + 1), kSecret, now));

  EXPECT_FALSE(verify_token("", kSecret, now));
  EXPECT_FALSE(verify_token("a.b", kSecret, now));
  EXPECT_FALSE(verify_token(std::string(kMaxTokenBytes + 1, 'a'), kSecret, now));
}

TEST(Token, ParsesGrants) {
  EXPECT_EQ(*parse_grants("publish,subscribe"), kGrantPublish | kGrantSubscribe);
  EXPECT_EQ(*parse_grants("subscribe"), kGrantSubscribe);
  EXPECT_FALSE(parse_grants("publish,admin"));
}

proto::PoseFrame frame_of(const core::PoseParams& pose, uint64_t seq) {
  proto::PoseFrame f;
  encode_pose(pose, f);
  f.set_sequence(seq);
  f.set_capture_time_us(unix_time_us());
  return f;
}

TEST(Protocol, PoseRoundTripsThroughHalves) {
  core::PoseParams pose{};
  for (size_t i = 0; i < pose.size(); ++i) pose[i] = 0.01f * static_cast<float>(i) - 0.3f;
  pose[0] = 12.345678f;  // the root stays f32
  auto f = frame_of(pose, 1);
  EXPECT_EQ(f.pose().size(), kPoseBytes);
  core::PoseParams back{};
  ASSERT_FALSE(decode_pose(f, back));
  EXPECT_EQ(back[0], pose[0]);
  for (size_t i = 3; i < pose.size(); ++i) EXPECT_NEAR(back[i], pose[i], 1e-3) << i;
  // The envelope stays near the ~180 bytes DESIGN.md §7 budgets.
  proto::ServerMessage m;
  *m.mutable_frame() = f;
  m.mutable_frame()->set_stream_id(7);
  m.mutable_frame()->set_server_delay_us(1500);
  EXPECT_LE(m.ByteSizeLong(), 200u);
}

TEST(Protocol, RefusesBadFrames) {
  core::PoseParams pose{}, out{};
  auto f = frame_of(pose, 1);
  f.mutable_pose()->pop_back();
  auto r = decode_pose(f, out);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code, proto::ERROR_INVALID_FRAME);
  EXPECT_NE(r->message.find("pose: 163 bytes"), std::string::npos);

  f = frame_of(pose, 1);
  f.mutable_pose()->push_back('\0');
  r = decode_pose(f, out);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("pose: 165 bytes"), std::string::npos);

  pose[1] = std::numeric_limits<float>::quiet_NaN();
  r = decode_pose(frame_of(pose, 1), out);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("pose[1]: not finite"), std::string::npos);

  pose[1] = 0;
  pose[10] = 9.0f;  // joint 2's axis-angle beyond 2π
  r = decode_pose(frame_of(pose, 1), out);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("axis-angle"), std::string::npos);

  pose[10] = 0;
  f = frame_of(pose, 1);
  (*f.mutable_pose())[12] = '\x00';
  (*f.mutable_pose())[13] = '\x7c';  // +inf in f16
  r = decode_pose(f, out);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("pose[3]: not finite"), std::string::npos);
}

TEST(Protocol, DecodesEnvelopesWithLimits) {
  proto::ClientMessage m, out;
  m.mutable_join()->set_room("lobby");
  const std::string bytes = m.SerializeAsString();
  auto span = std::as_bytes(std::span(bytes.data(), bytes.size()));
  EXPECT_FALSE(decode_client_message(span, 4096, out));
  auto r = decode_client_message(span.first(span.size() - 2), 4096, out);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code, proto::ERROR_BAD_MESSAGE);
  r = decode_client_message(span, 4, out);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code, proto::ERROR_MESSAGE_TOO_LARGE);
  r = decode_client_message({}, 4096, out);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("without a body"), std::string::npos);

  for (const std::string& room : std::vector<std::string>{"", ".hidden", "has space", "a/b", std::string(65, 'r')}) {
    proto::ClientMessage j;
    j.mutable_join()->set_room(room);
    auto refusal = check_client_message(j);
    ASSERT_TRUE(refusal) << room;
    EXPECT_EQ(refusal->code, proto::ERROR_INVALID_ROOM) << room;
  }
  proto::ClientMessage j;
  j.mutable_join()->set_room("ok-room_1.2");
  j.mutable_join()->set_avatar_id("not-hex");
  auto refusal = check_client_message(j);
  ASSERT_TRUE(refusal);
  EXPECT_EQ(refusal->code, proto::ERROR_UNKNOWN_AVATAR);
}

TEST(Protocol, OriginAllowlist) {
  EXPECT_TRUE(origin_allowed("", "example.com", {}, false));
  EXPECT_TRUE(origin_allowed("https://example.com", "example.com", {}, false));
  EXPECT_FALSE(origin_allowed("https://evil.example", "example.com", {}, false));
  EXPECT_TRUE(origin_allowed("https://app.example", "example.com", {"https://app.example"}, false));
  EXPECT_TRUE(origin_allowed("https://evil.example", "example.com", {"*"}, false));
  EXPECT_TRUE(origin_allowed("http://localhost:5173", "127.0.0.1:8080", {}, true));
  EXPECT_FALSE(origin_allowed("http://localhost:5173", "127.0.0.1:8080", {}, false));
  EXPECT_FALSE(origin_allowed("http://localhost.evil.example", "127.0.0.1:8080", {}, true));
}

SharedMessage frame_message(uint32_t stream, uint64_t seq) {
  proto::ServerMessage m;
  m.mutable_frame()->set_stream_id(stream);
  m.mutable_frame()->set_sequence(seq);
  return encode(std::move(m));
}

TEST(Outbox, LatestWinsPerStreamAndControlFirst) {
  Outbox box(1 << 20);
  const auto t = Clock::now();
  EXPECT_EQ(box.push_frame(1, frame_message(1, 1)), Outbox::Push::kQueued);
  EXPECT_EQ(box.push_frame(2, frame_message(2, 1)), Outbox::Push::kAppended);
  EXPECT_EQ(box.push_frame(1, frame_message(1, 2)), Outbox::Push::kReplaced);
  proto::ServerMessage pong;
  pong.mutable_pong()->set_client_time_us(5);
  EXPECT_EQ(box.push_control(encode(pong)), Outbox::Push::kAppended);
  EXPECT_EQ(box.dropped(), 1u);
  auto a = box.pop(t);
  ASSERT_TRUE(a && a->message.has_pong());
  box.completed();
  auto b = box.pop(t);
  ASSERT_TRUE(b && b->message.has_frame());
  EXPECT_EQ(b->message.frame().stream_id(), 1u);
  EXPECT_EQ(b->message.frame().sequence(), 2u);  // the newer frame took the older one's place
  box.completed();
  auto c = box.pop(t);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->message.frame().stream_id(), 2u);
  EXPECT_TRUE(box.stalled(t + std::chrono::seconds(10), std::chrono::seconds(1)));  // c in flight since t
  box.completed();
  EXPECT_FALSE(box.pop(t));
  // A stream that leaves takes its unsent frame with it, counted as dropped; the others stay.
  box.push_frame(1, frame_message(1, 3));
  box.push_frame(2, frame_message(2, 3));
  EXPECT_EQ(box.drop_stream(1), 1u);
  EXPECT_EQ(box.drop_stream(7), 0u);
  EXPECT_EQ(box.dropped(), 2u);
  auto d = box.pop(t);
  ASSERT_TRUE(d && d->message.has_frame());
  EXPECT_EQ(d->message.frame().stream_id(), 2u);
  box.completed();
  EXPECT_FALSE(box.pop(t));
}

// The outbox's queue: first in, first out across its wrap and its growth; erase_if keeps order.
// keep_older (a fan-out window): a stream's frame that only waits for the window is kept, and the
// next one queues behind it — at most two; a third replaces the newer; with a write in flight the
// viewer is behind, and latest-wins replaces as always.
TEST(Outbox, KeepOlderQueuesTwoFramesOfAStreamWhileNothingIsInFlight) {
  Outbox box(1 << 20);
  const auto t = Clock::now();
  EXPECT_EQ(box.push_frame(1, frame_message(1, 1), nullptr, true), Outbox::Push::kQueued);
  EXPECT_EQ(box.push_frame(2, frame_message(2, 1), nullptr, true), Outbox::Push::kAppended);
  EXPECT_EQ(box.push_frame(1, frame_message(1, 2), nullptr, true), Outbox::Push::kKeptOlder);
  EXPECT_EQ(box.push_frame(1, frame_message(1, 3), nullptr, true), Outbox::Push::kReplaced);  // of 2, not 1
  EXPECT_EQ(box.dropped(), 1u);
  std::vector<SharedMessage> batch;
  box.pop_batch(t, 64, 1 << 20, batch);
  ASSERT_EQ(batch.size(), 3u);
  EXPECT_EQ(batch[0]->message.frame().sequence(), 1u);
  EXPECT_EQ(batch[1]->message.frame().stream_id(), 2u);
  EXPECT_EQ(batch[2]->message.frame().sequence(), 3u);
  // In flight: behind, so the newer replaces.
  EXPECT_EQ(box.push_frame(1, frame_message(1, 4), nullptr, true), Outbox::Push::kAppended);
  EXPECT_EQ(box.push_frame(1, frame_message(1, 5), nullptr, true), Outbox::Push::kReplaced);
  box.completed();
  // Written: frame 5 only waits again, so 6 queues behind it; a stream that leaves takes both.
  EXPECT_EQ(box.push_frame(1, frame_message(1, 6), nullptr, true), Outbox::Push::kKeptOlder);
  EXPECT_EQ(box.push_frame(1, frame_message(1, 7)), Outbox::Push::kReplaced) << "without keep_older: latest-wins";
  EXPECT_EQ(box.drop_stream(1), 2u);
  EXPECT_EQ(box.dropped(), 5u);  // 2, 4 and 6 replaced, 5 and 7 left with their stream
}

TEST(Outbox, RingQueueKeepsOrderAcrossWrapGrowthAndErase) {
  protocol::RingQueue<int> q;
  int next_in = 0, next_out = 0;
  for (int round = 0; round < 50; ++round) {
    for (int k = 0; k < round % 7 + 1; ++k) q.push_back(next_in++);  // grows to 8, wraps often
    for (int k = 0; k < round % 5 + 1 && !q.empty(); ++k) {
      ASSERT_EQ(q.front(), next_out++);
      q.pop_front();
    }
    ASSERT_EQ(q.size(), static_cast<size_t>(next_in - next_out));
  }
  const size_t before = q.size();
  const size_t evens = q.erase_if([](int v) { return v % 2 == 0; });
  EXPECT_EQ(q.size() + evens, before);
  int previous = -1;
  for (size_t i = 0; i < q.size(); ++i) {
    EXPECT_EQ(q[i] % 2, 1);
    EXPECT_GT(q[i], previous);
    previous = q[i];
  }
  q.clear();
  EXPECT_TRUE(q.empty());
  q.push_back(7);
  EXPECT_EQ(q.front(), 7);
}

TEST(Outbox, StallAndControlBound) {
  Outbox box(300);
  const auto t = Clock::now();
  box.push_frame(1, frame_message(1, 1));
  ASSERT_TRUE(box.pop(t));
  EXPECT_FALSE(box.stalled(t + std::chrono::milliseconds(500), std::chrono::seconds(1)));
  EXPECT_TRUE(box.stalled(t + std::chrono::seconds(2), std::chrono::seconds(1)));
  box.completed();
  EXPECT_FALSE(box.stalled(t + std::chrono::seconds(2), std::chrono::seconds(1)));
  proto::ServerMessage big;
  big.mutable_error()->set_message(std::string(200, 'x'));
  EXPECT_NE(box.push_control(encode(big)), Outbox::Push::kOverflow);
  EXPECT_EQ(box.push_control(encode(big)), Outbox::Push::kOverflow);
}

// A connection whose writes complete when the test says so.
class FakeConnection final : public Connection {
 public:
  FakeConnection(std::optional<TokenClaims> c, const HubLimits& limits) : Connection("test", "fake", std::move(c), limits) {}
  void wake() override { ++wakes; }
  void wake_here() override { ++wakes_here; }
  void abort() override { aborted = true; }
  void join_group(std::shared_ptr<WakeGroup> g) { set_wake_group(std::move(g)); }
  // Everything queued, as if written.
  std::vector<proto::ServerMessage> drain(Metrics& metrics) {
    std::vector<proto::ServerMessage> out;
    while (auto m = outbox().pop(Clock::now())) {
      out.push_back(m->message);
      written(*m, metrics);
    }
    return out;
  }
  int wakes = 0, wakes_here = 0;
  bool aborted = false;
};

// A wake group whose runs the test makes, on its own thread.
class CountingWakeGroup final : public WakeGroup {
 public:
  int scheduled = 0;

 protected:
  void schedule() override { ++scheduled; }
};

class HubTest : public ::testing::Test {
 protected:
  HubTest()
      : store_(AvatarStore::from_models({std::make_shared<core::Model>(test::small_demo_model())})),
        hub_(*store_, bus_, metrics_, HubLimits{}) {}

  std::shared_ptr<FakeConnection> connect(std::optional<TokenClaims> c = std::nullopt) {
    auto conn = std::make_shared<FakeConnection>(std::move(c), hub_.limits());
    hub_.on_open(conn);
    return conn;
  }
  void join(const std::shared_ptr<FakeConnection>& c, const std::string& room, bool publish) {
    proto::ClientMessage m;
    m.mutable_join()->set_room(room);
    if (publish) m.mutable_join()->set_avatar_id(store_->avatars().front()->info.content_id());
    hub_.on_message(c, m, m.ByteSizeLong());
  }
  void publish(const std::shared_ptr<FakeConnection>& c, uint64_t seq) {
    proto::ClientMessage m;
    *m.mutable_frame() = frame_of(core::PoseParams{}, seq);
    hub_.on_message(c, m, m.ByteSizeLong());
  }

  std::unique_ptr<AvatarStore> store_;
  InProcessBus bus_;
  Metrics metrics_;
  Hub hub_;
};

TEST_F(HubTest, FansOutLatestWinsAndLateJoinGetsState) {
  auto pub = connect();
  auto fast = connect();
  auto slow = connect();
  join(pub, "room", true);
  join(fast, "room", false);
  join(slow, "room", false);
  auto welcome = fast->drain(metrics_);
  ASSERT_FALSE(welcome.empty());
  ASSERT_TRUE(welcome[0].has_welcome());
  EXPECT_EQ(welcome[0].welcome().participants_size(), 2);
  slow->drain(metrics_);
  pub->drain(metrics_);
  for (uint64_t s = 1; s <= 5; ++s) {
    publish(pub, s);
    auto got = fast->drain(metrics_);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].frame().sequence(), s);
    EXPECT_EQ(got[0].frame().stream_id(), welcome[0].welcome().participants(0).stream_id());
    EXPECT_GE(got[0].frame().server_delay_us(), 0);  // one clock here: receipt is after capture
  }
  // `slow` never wrote: it holds only the newest frame, and four were dropped.
  auto got = slow->drain(metrics_);
  ASSERT_GE(got.size(), 1u);
  EXPECT_EQ(got.back().frame().sequence(), 5u);
  EXPECT_EQ(metrics_.frames_dropped.load(), 4u);
  EXPECT_TRUE(pub->drain(metrics_).empty());  // no echo of its own stream

  auto late = connect();
  join(late, "room", false);
  auto w = late->drain(metrics_);
  ASSERT_TRUE(w[0].has_welcome());
  ASSERT_EQ(w[0].welcome().latest_frames_size(), 1);
  EXPECT_EQ(w[0].welcome().latest_frames(0).sequence(), 5u);
  EXPECT_EQ(fast->drain(metrics_).size(), 1u);  // ParticipantJoined of `late`

  hub_.on_close(pub, "gone");
  auto left = fast->drain(metrics_);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_TRUE(left[0].has_participant_left());
  EXPECT_EQ(hub_.participant_count(), 3);
}

// The fan-out walks a flat list of the room's viewers kept beside its members: whoever leaves or
// closes is off it at once, a publisher that also watches is not sent its own stream, and one who
// comes back is on it once (one copy of each frame).
TEST_F(HubTest, TheFanOutFollowsWhoIsInTheRoom) {
  auto pub = connect();
  auto other = connect();  // publishes and watches
  join(pub, "list", true);
  join(other, "list", true);
  std::vector<std::shared_ptr<FakeConnection>> viewers;
  for (int i = 0; i < 4; ++i) {
    viewers.push_back(connect());
    join(viewers.back(), "list", false);
  }
  auto frames_of = [&](const std::shared_ptr<FakeConnection>& c) {
    size_t n = 0;
    for (const auto& m : c->drain(metrics_)) n += m.has_frame() ? 1 : 0;
    return n;
  };
  auto drain_all = [&] {
    pub->drain(metrics_);
    other->drain(metrics_);
    for (auto& v : viewers) v->drain(metrics_);
  };
  drain_all();
  uint64_t sequence = 0;
  publish(pub, ++sequence);
  EXPECT_EQ(frames_of(pub), 0u);  // not its own stream
  EXPECT_EQ(frames_of(other), 1u);
  for (auto& v : viewers) EXPECT_EQ(frames_of(v), 1u);

  proto::ClientMessage leave;
  leave.mutable_leave();
  hub_.on_message(viewers[1], leave, leave.ByteSizeLong());  // leaves the room
  hub_.on_close(viewers[2], "gone");                         // its connection closed
  drain_all();
  publish(pub, ++sequence);
  EXPECT_EQ(frames_of(viewers[0]), 1u);
  EXPECT_EQ(frames_of(viewers[1]), 0u);
  EXPECT_EQ(frames_of(viewers[2]), 0u);
  EXPECT_EQ(frames_of(viewers[3]), 1u);
  EXPECT_EQ(frames_of(other), 1u);

  join(viewers[1], "list", false);  // back
  drain_all();
  publish(pub, ++sequence);
  EXPECT_EQ(frames_of(viewers[1]), 1u);
  drain_all();
  publish(other, 1);
  EXPECT_EQ(frames_of(pub), 1u);
  EXPECT_EQ(frames_of(other), 0u);
  EXPECT_EQ(frames_of(viewers[0]), 1u);
  EXPECT_EQ(frames_of(viewers[1]), 1u);
  EXPECT_EQ(frames_of(viewers[2]), 0u);
}

TEST_F(HubTest, RefusalsNameTheProblemAndTheRoomGoesOn) {
  auto c = connect();
  publish(c, 1);
  auto e = c->drain(metrics_);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].error().code(), proto::ERROR_NOT_JOINED);
  join(c, "room", false);
  c->drain(metrics_);
  publish(c, 1);
  e = c->drain(metrics_);
  EXPECT_EQ(e[0].error().code(), proto::ERROR_NOT_PUBLISHING);
  join(c, "other", false);
  e = c->drain(metrics_);
  EXPECT_EQ(e[0].error().code(), proto::ERROR_ALREADY_JOINED);

  auto p = connect();
  join(p, "room", true);
  p->drain(metrics_);
  publish(p, 5);
  publish(p, 5);
  e = p->drain(metrics_);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].error().code(), proto::ERROR_INVALID_FRAME);
  EXPECT_NE(e[0].error().message().find("does not increase"), std::string::npos);
  EXPECT_EQ(c->drain(metrics_).size(), 2u);  // ParticipantJoined, then the one good frame
}

TEST_F(HubTest, TokensBindRoomAndGrants) {
  const int64_t now = 1'800'000'000;
  auto t = claims(now);
  t.grants = kGrantSubscribe;
  auto viewer = connect(t);
  join(viewer, "elsewhere", false);
  auto e = viewer->drain(metrics_);
  EXPECT_EQ(e[0].error().code(), proto::ERROR_PERMISSION_DENIED);
  EXPECT_NE(e[0].error().message().find("token is for room 'lobby'"), std::string::npos);
  join(viewer, "lobby", true);
  e = viewer->drain(metrics_);
  EXPECT_EQ(e[0].error().code(), proto::ERROR_PERMISSION_DENIED);
  EXPECT_NE(e[0].error().message().find("no publish grant"), std::string::npos);
  join(viewer, "lobby", false);
  e = viewer->drain(metrics_);
  ASSERT_TRUE(e[0].has_welcome());
  EXPECT_EQ(e[0].welcome().participants(0).identity(), "alice");
}

TEST_F(HubTest, StalledSubscriberIsDisconnected) {
  HubLimits limits;
  limits.slow_timeout = std::chrono::milliseconds(1);
  InProcessBus bus;
  Hub hub(*store_, bus, metrics_, limits);
  auto pub = std::make_shared<FakeConnection>(std::nullopt, limits);
  auto stuck = std::make_shared<FakeConnection>(std::nullopt, limits);
  hub.on_open(pub);
  hub.on_open(stuck);
  proto::ClientMessage m;
  m.mutable_join()->set_room("r");
  hub.on_message(stuck, m, 0);
  m.mutable_join()->set_avatar_id(store_->avatars().front()->info.content_id());
  hub.on_message(pub, m, 0);
  ASSERT_TRUE(stuck->outbox().pop(Clock::now()));  // a write starts and never completes
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  proto::ClientMessage f;
  *f.mutable_frame() = frame_of(core::PoseParams{}, 1);
  hub.on_message(pub, f, 0);
  EXPECT_TRUE(stuck->aborted);
  EXPECT_EQ(metrics_.slow_disconnects.load(), 1u);
  EXPECT_EQ(hub.participant_count(), 1);
}

// One frame to N subscribers costs the same heap allocations as to one: the frame is decoded and
// encoded once, and what each subscriber gets (a slot in its outbox, a wake) takes no memory of
// its own once the queues have grown to their working size.
TEST_F(HubTest, AFrameToManySubscribersAllocatesNothingPerSubscriber) {
  if (!SPLATCAST_COUNTS_ALLOCATIONS) GTEST_SKIP() << "the sanitizer build has its own operator new";
  auto allocations_per_frame = [&](const std::string& room, int subscribers) {
    auto pub = connect();
    join(pub, room, true);
    std::vector<std::shared_ptr<FakeConnection>> subs;
    for (int i = 0; i < subscribers; ++i) {
      subs.push_back(connect());
      join(subs.back(), room, false);
    }
    auto drain_all = [&] {
      pub->drain(metrics_);
      for (auto& c : subs) c->drain(metrics_);
    };
    drain_all();
    uint64_t sequence = 0;
    for (int i = 0; i < 64; ++i) {  // warm-up: every queue at its working size
      publish(pub, ++sequence);
      drain_all();
    }
    uint64_t total = 0;
    constexpr int kFrames = 100;
    for (int i = 0; i < kFrames; ++i) {
      t_allocations = 0;
      t_counting = true;
      publish(pub, ++sequence);
      t_counting = false;
      total += t_allocations;
      for (auto& c : subs) EXPECT_FALSE(c->outbox().empty());
      drain_all();
    }
    return static_cast<double>(total) / kFrames;
  };
  const double one = allocations_per_frame("one", 1);
  const double many = allocations_per_frame("many", 200);
  fmt::print("heap allocations per published frame: {:.2f} to 1 subscriber, {:.2f} to 200\n", one, many);
  EXPECT_GT(one, 0.0);  // the counter counts (decoding and encoding the frame allocate)
  EXPECT_LE(many, one + 0.05) << "allocations grow with the subscribers";
}

// The connections of one I/O thread are woken by one run of its group per frame, not one post
// each; connections without a group are woken one by one as before.
TEST_F(HubTest, AFrameWakesEachThreadsConnectionsInOneRun) {
  auto group_a = std::make_shared<CountingWakeGroup>(), group_b = std::make_shared<CountingWakeGroup>();
  auto pub = connect();
  join(pub, "threads", true);
  std::vector<std::shared_ptr<FakeConnection>> subs;
  for (int i = 0; i < 30; ++i) {
    auto c = std::make_shared<FakeConnection>(std::nullopt, hub_.limits());
    if (i % 3 != 2) c->join_group(i % 3 == 0 ? group_a : group_b);  // 10 on each thread, 10 without one
    hub_.on_open(c);
    join(c, "threads", false);
    c->drain(metrics_);
    subs.push_back(c);
  }
  pub->drain(metrics_);
  for (auto& c : subs) {
    c->drain(metrics_);  // the later ones' joins
    c->wakes = 0;
  }
  publish(pub, 1);
  EXPECT_EQ(group_a->scheduled, 1);
  EXPECT_EQ(group_b->scheduled, 1);
  int direct = 0;
  for (auto& c : subs) direct += c->wakes;
  EXPECT_EQ(direct, 10);  // the ones without a group
  publish(pub, 2);  // outboxes not drained: latest-wins replaces, nothing new to wake
  EXPECT_EQ(group_a->scheduled, 1);
  group_a->run();
  group_b->run();
  for (int i = 0; i < 30; ++i) EXPECT_EQ(subs[i]->wakes_here, i % 3 != 2 ? 1 : 0) << i;
  for (auto& c : subs) {
    auto got = c->drain(metrics_);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].frame().sequence(), 2u);
  }
  publish(pub, 3);  // the next frame schedules a new run
  EXPECT_EQ(group_a->scheduled, 2);
}

// An audience: every publisher is on the roster, watchers only up to the bound; later watchers
// get every frame and a Welcome naming the publishers, but nobody hears of them joining or leaving.
TEST(DemoPlacement, TurnsTheMotionToTheFrontAndCentresItOnItsPlace) {
  // A subject recorded facing +X (turned 90 degrees about the vertical), standing around (3, 0, -2)
  // and swaying 0.2 m along its own forward axis; one frame also bends the knee.
  core::PoseSequence motion;
  for (int i = 0; i < 20; ++i) {
    core::PoseParams p{};
    const float sway = 0.2f * std::sin(0.3f * static_cast<float>(i));
    p[0] = 3.0f + sway;
    p[1] = 0.95f;
    p[2] = -2.0f;
    p[4] = static_cast<float>(M_PI / 2) + 0.1f * std::sin(0.5f * static_cast<float>(i));  // yaw about +Y, wobbling
    p[6 + 3 * 4] = 0.5f * static_cast<float>(i == 7);  // a body joint: left as it is
    motion.frames.push_back(p);
  }
  const auto placed = server::place_demo_motion(motion, -0.6f);
  ASSERT_EQ(placed.frames.size(), motion.frames.size());
  double mx = 0, mz = 0, fx = 0, fz = 0;
  for (size_t i = 0; i < placed.frames.size(); ++i) {
    const auto& p = placed.frames[i];
    mx += p[0];
    mz += p[2];
    const core::Mat3d r = core::rodrigues(core::Vec3d(p[3], p[4], p[5]));
    fx += r(0, 2);
    fz += r(2, 2);
    EXPECT_FLOAT_EQ(p[1], 0.95f);  // height untouched
    EXPECT_FLOAT_EQ(p[6 + 3 * 4], motion.frames[i][6 + 3 * 4]);
    // The sway was along +X (the subject's forward); facing +Z now, it is along Z.
    EXPECT_NEAR(p[0], -0.6f, 0.03f) << i;
  }
  const double n = static_cast<double>(placed.frames.size());
  EXPECT_NEAR(mx / n, -0.6, 1e-4);
  EXPECT_NEAR(mz / n, 0.0, 1e-4);
  EXPECT_NEAR(std::atan2(fx, fz), 0.0, 1e-3);  // the mean heading is the front
  // The motion's shape is kept: distances between frames' roots on the floor are unchanged.
  const auto dist = [](const core::PoseParams& a, const core::PoseParams& b) { return std::hypot(a[0] - b[0], a[2] - b[2]); };
  EXPECT_NEAR(dist(placed.frames[3], placed.frames[11]), dist(motion.frames[3], motion.frames[11]), 1e-4);
}

TEST(Roster, WatchersPastTheBoundJoinSilently) {
  auto store = AvatarStore::from_models({std::make_shared<core::Model>(test::small_demo_model())});
  InProcessBus bus;
  Metrics metrics;
  HubLimits limits;
  limits.roster_watchers = 3;
  Hub hub(*store, bus, metrics, limits);
  auto connect = [&] {
    auto c = std::make_shared<FakeConnection>(std::nullopt, hub.limits());
    hub.on_open(c);
    return c;
  };
  auto join = [&](const std::shared_ptr<FakeConnection>& c, bool publish) {
    proto::ClientMessage m;
    m.mutable_join()->set_room("stage");
    if (publish) m.mutable_join()->set_avatar_id(store->avatars().front()->info.content_id());
    hub.on_message(c, m, m.ByteSizeLong());
  };
  auto count = [](const std::vector<proto::ServerMessage>& got, proto::ServerMessage::BodyCase kind) {
    return std::count_if(got.begin(), got.end(), [&](const auto& m) { return m.body_case() == kind; });
  };
  auto performer = connect();
  join(performer, true);
  ASSERT_TRUE(performer->drain(metrics)[0].has_welcome());
  std::vector<std::shared_ptr<FakeConnection>> audience;
  for (int i = 0; i < 10; ++i) {
    audience.push_back(connect());
    join(audience.back(), false);
  }
  EXPECT_EQ(count(performer->drain(metrics), proto::ServerMessage::kParticipantJoined), 3);
  auto last = audience.back()->drain(metrics);
  ASSERT_TRUE(last[0].has_welcome());
  // The performer, the three announced watchers and the joiner itself.
  const auto& w = last[0].welcome();
  ASSERT_EQ(w.participants_size(), 5);
  EXPECT_EQ(std::count_if(w.participants().begin(), w.participants().end(), [](const auto& p) { return p.stream_id() != 0; }), 1);
  EXPECT_TRUE(std::any_of(w.participants().begin(), w.participants().end(),
                          [&](const auto& p) { return p.participant_id() == w.participant_id(); }));
  for (auto& a : audience) a->drain(metrics);

  // Frames reach every watcher, announced or not.
  proto::ClientMessage frame;
  *frame.mutable_frame() = frame_of(core::PoseParams{}, 1);
  hub.on_message(performer, frame, frame.ByteSizeLong());
  for (auto& a : audience) {
    auto got = a->drain(metrics);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].frame().sequence(), 1u);
  }
  // A second publisher is announced to everyone.
  auto guest = connect();
  join(guest, true);
  guest->drain(metrics);
  EXPECT_EQ(count(performer->drain(metrics), proto::ServerMessage::kParticipantJoined), 1);
  for (auto& a : audience) EXPECT_EQ(count(a->drain(metrics), proto::ServerMessage::kParticipantJoined), 1);
  // A silent watcher leaves silently; an announced one is seen to leave.
  hub.on_close(audience.back(), "gone");
  EXPECT_TRUE(performer->drain(metrics).empty());
  hub.on_close(audience.front(), "gone");
  EXPECT_EQ(count(performer->drain(metrics), proto::ServerMessage::kParticipantLeft), 1);
  EXPECT_EQ(hub.participant_count(), 10);
}

}  // namespace
}  // namespace splatcast::server
