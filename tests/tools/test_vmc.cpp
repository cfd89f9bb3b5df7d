// VMC ingest: the receiver against a sender written with oscpack (known SMPL-X motions played as
// humanoid bones), its handling of bad input, and splatcast-publish --source vmc:// end to end.
#include <gtest/gtest.h>

#include <osc/OscOutboundPacketStream.h>
#include <osc/OscReceivedElements.h>

#include <cmath>
#include <cstring>

#include "splatcast/core/motion.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/vmc.h"
#include "server/server_process.h"
#include "tools/vmc_sender.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

using namespace splatcast;

namespace {

std::span<const std::byte> bytes_of(const std::vector<char>& v) { return std::as_bytes(std::span(v)); }

struct Collected {
  std::vector<std::string> warnings;
  mocap::VmcReceiver::Warn sink() {
    return [this](const std::string& s) { warnings.push_back(s); };
  }
  size_t count(const std::string& needle) const {
    size_t n = 0;
    for (const auto& w : warnings) n += w.find(needle) != std::string::npos;
    return n;
  }
};

mocap::VmcReceiver make_receiver(Collected& log) {
  return mocap::VmcReceiver(core::standard_rest_joints(), mocap::default_expression_map(), {}, log.sink());
}

// Plays `motion` through a receiver; checks every frame against the source within `degrees`.
void expect_motion_round_trip(const core::PoseSequence& motion, const test::VmcSendOptions& options, double degrees) {
  Collected log;
  auto rx = make_receiver(log);
  double worst = 0, worst_translation = 0;
  size_t frames = 0;
  for (size_t f = 0; f < motion.frames.size(); ++f) {
    rx.feed(bytes_of(test::vmc_bundle(motion.frames[f], options)), 1'000'000 + static_cast<int64_t>(f) * 33'333);
    auto got = rx.take_frame(1'000'000 + static_cast<int64_t>(f) * 33'333);
    ASSERT_TRUE(got) << "frame " << f << " produced nothing";
    worst = std::max(worst, test::max_joint_error_degrees(got->pose, motion.frames[f]));
    for (int a : {0, 2}) {
      const double expected = motion.frames[f][static_cast<size_t>(a)] - motion.frames[0][static_cast<size_t>(a)];
      worst_translation = std::max(worst_translation, std::fabs(got->pose[static_cast<size_t>(a)] - expected));
    }
    worst_translation = std::max(worst_translation, static_cast<double>(std::fabs(got->pose[1] - motion.frames[f][1])));
    ++frames;
  }
  EXPECT_EQ(frames, motion.frames.size());
  EXPECT_LT(worst, degrees) << "worst joint error over " << frames << " frames";
  EXPECT_LT(worst_translation, 1e-3) << "root translation";
  EXPECT_EQ(rx.counters().malformed, 0u);
  EXPECT_EQ(rx.counters().retarget_errors, 0u);
}

}  // namespace

TEST(VmcReceiver, KnownMotionsRoundTripWithinTwoDegrees) {
  for (const char* name : {"walk", "wave", "squat"}) {
    SCOPED_TRACE(name);
    auto motion = core::procedural_motion(name, 2.0, 30.0);
    ASSERT_TRUE(motion.ok()) << motion.message();
    expect_motion_round_trip(*motion, {}, 0.05);
  }
}

TEST(VmcReceiver, SenderOfAnotherSizeAndWithoutRootOrFrameMarks) {
  auto motion = core::procedural_motion("walk", 1.0, 30.0);
  ASSERT_TRUE(motion.ok());
  test::VmcSendOptions o;
  o.scale = 0.8;  // a smaller avatar: rotations as they are, the root scaled onto ours
  o.root = false;
  o.mark_frames = false;  // a frame per bundle
  expect_motion_round_trip(*motion, o, 0.05);
}

TEST(VmcReceiver, ExpressionsThroughTheMapAndUnmappedListedOnce) {
  Collected log;
  auto rx = make_receiver(log);
  test::VmcSendOptions o;
  o.blends = {{"A", 0.5f}, {"Blink", 1.0f}, {"Neutral", 1.0f}, {"LookUp", 0.3f}};
  for (int k = 0; k < 3; ++k) {
    rx.feed(bytes_of(test::vmc_bundle(core::rest_pose(), o)), 1000 * k);
    auto f = rx.take_frame(1000 * k);
    ASSERT_TRUE(f);
    EXPECT_FLOAT_EQ(f->pose[core::kExpression + 0], 1.0f);  // A → e0 × 2
    EXPECT_FLOAT_EQ(f->pose[core::kExpression + 5], 1.5f);  // Blink → e5 × 1.5
  }
  EXPECT_EQ(log.count("'neutral'"), 1u);
  EXPECT_EQ(log.count("'lookup'"), 1u);

  auto custom = mocap::parse_expression_map(R"({"version": 1, "map": {"Neutral": {"9": -0.5}}})");
  ASSERT_TRUE(custom.ok()) << custom.message();
  mocap::VmcReceiver rx2(core::standard_rest_joints(), *custom, {}, log.sink());
  rx2.feed(bytes_of(test::vmc_bundle(core::rest_pose(), o)), 0);
  auto f = rx2.take_frame(0);
  ASSERT_TRUE(f);
  EXPECT_FLOAT_EQ(f->pose[core::kExpression + 9], -0.5f);
  EXPECT_FLOAT_EQ(f->pose[core::kExpression + 0], 0.0f);
  // The map's own errors name the problem.
  EXPECT_NE(mocap::parse_expression_map(R"({"version": 1, "map": {"A": {"12": 1}}})").message().find("index '12'"), std::string::npos);
  EXPECT_NE(mocap::parse_expression_map(R"({"version": 2, "map": {}})").message().find("version"), std::string::npos);
  EXPECT_NE(mocap::parse_expression_map("[1,2").message().find("not a JSON object"), std::string::npos);
  auto again = mocap::parse_expression_map(mocap::expression_map_json(mocap::default_expression_map()));
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(again->by_name.size(), mocap::default_expression_map().by_name.size());
}

TEST(VmcReceiver, BundleTimeTagsBecomeCaptureTimes) {
  Collected log;
  auto rx = make_receiver(log);
  const int64_t now = 1'765'000'000'000'000;  // µs since the epoch
  test::VmcSendOptions o;
  o.time_tag = test::osc_time_tag(now - 12'345);
  rx.feed(bytes_of(test::vmc_bundle(core::rest_pose(), o)), now);
  auto f = rx.take_frame(now);
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->from_time_tag);
  EXPECT_NEAR(static_cast<double>(f->capture_time_us), static_cast<double>(now - 12'345), 1.0);
  // A tag far from this clock (another epoch, a sender's uptime) is not trusted: receipt time.
  o.time_tag = test::osc_time_tag(now - 3'600'000'000LL);
  rx.feed(bytes_of(test::vmc_bundle(core::rest_pose(), o)), now + 10);
  f = rx.take_frame(now + 10);
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->from_time_tag);
  EXPECT_EQ(f->capture_time_us, now + 10);
  EXPECT_EQ(log.count("time tags"), 1u);
}

TEST(VmcReceiver, MissingBonesAndNaNHoldTheLastValue) {
  Collected log;
  auto rx = make_receiver(log);
  auto motion = core::procedural_motion("wave", 1.0, 30.0);
  ASSERT_TRUE(motion.ok());
  rx.feed(bytes_of(test::vmc_bundle(motion->frames[10])), 0);
  ASSERT_TRUE(rx.take_frame(0));
  // Frame 20 without the right arm (16, 18, 20 are the left; 17, 19, 21 the right).
  test::VmcSendOptions skip;
  skip.skip_joints = {17, 19, 21};
  rx.feed(bytes_of(test::vmc_bundle(motion->frames[20], skip)), 1);
  auto f = rx.take_frame(1);
  ASSERT_TRUE(f);
  core::PoseParams expected = motion->frames[20];
  for (int j : {17, 19, 21}) {
    for (int a = 0; a < 3; ++a) expected[static_cast<size_t>(core::kBodyPose + 3 * (j - 1) + a)] = motion->frames[10][static_cast<size_t>(core::kBodyPose + 3 * (j - 1) + a)];
  }
  EXPECT_LT(test::max_joint_error_degrees(f->pose, expected), 0.05);

  // A NaN in one bone: that bone holds, the frame goes on, logged once however often it comes.
  std::vector<char> buffer(1024);
  for (int k = 0; k < 3; ++k) {
    osc::OutboundPacketStream p(buffer.data(), buffer.size());
    p << osc::BeginBundleImmediate << osc::BeginMessage("/VMC/Ext/Bone/Pos") << "LeftLowerArm" << 0.0f << 0.0f << 0.0f
      << std::nanf("") << 0.0f << 0.0f << 1.0f << osc::EndMessage << osc::BeginMessage("/VMC/Ext/OK") << 1 << osc::EndMessage
      << osc::EndBundle;
    rx.feed(std::as_bytes(std::span(buffer.data(), p.Size())), 2 + k);
  }
  EXPECT_EQ(rx.counters().non_finite, 3u);
  EXPECT_EQ(log.count("non-finite"), 1u);
  EXPECT_FALSE(rx.take_frame(10)) << "nothing moved, so no new frame";
}

TEST(VmcReceiver, MalformedAndUnknownInputIsCountedNotFatal) {
  Collected log;
  auto rx = make_receiver(log);
  std::vector<std::vector<char>> bad = {
      {},                                           // empty
      {'/', 'V', 'M', 'C'},                         // an address with no terminator or type tags
      {'#', 'b', 'u', 'n', 'd', 'l', 'e', '\0'},    // a bundle without its time tag
      {'x', 'y', 'z'},                              // not a multiple of four
  };
  std::vector<char> huge_size = {'#', 'b', 'u', 'n', 'd', 'l', 'e', '\0', 0, 0, 0, 0, 0, 0, 0, 1, 0x7f, 0, 0, 0};
  bad.push_back(huge_size);  // an element claiming 2 GB
  for (const auto& d : bad) rx.feed(bytes_of(d), 0);
  EXPECT_EQ(rx.counters().malformed, bad.size());

  std::vector<char> buffer(1024);
  auto send = [&](auto&& build) {
    osc::OutboundPacketStream p(buffer.data(), buffer.size());
    build(p);
    rx.feed(std::as_bytes(std::span(buffer.data(), p.Size())), 0);
  };
  for (int k = 0; k < 5; ++k) {
    send([](auto& p) { p << osc::BeginMessage("/avatar/parameters/Smile") << 1.0f << osc::EndMessage; });
    send([](auto& p) { p << osc::BeginMessage("/VMC/Ext/Bone/Pos") << "LeftWing" << 0.f << 0.f << 0.f << 0.f << 0.f << 0.f << 1.f << osc::EndMessage; });
    send([](auto& p) { p << osc::BeginMessage("/VMC/Ext/Bone/Pos") << 3.0f << osc::EndMessage; });
    send([](auto& p) { p << osc::BeginMessage("/VMC/Ext/Bone/Pos") << "Hips" << 1.0f << osc::EndMessage; });
    send([](auto& p) { p << osc::BeginMessage("/VMC/Ext/Bone/Pos") << "LeftIndexProximal" << 0.f << 0.f << 0.f << 0.f << 0.f << 0.f << 1.f << osc::EndMessage; });
  }
  EXPECT_EQ(rx.counters().unknown_addresses, 5u);
  EXPECT_EQ(rx.counters().unknown_bones, 5u);
  EXPECT_EQ(rx.counters().bad_arguments, 10u);
  EXPECT_EQ(rx.counters().ignored_bones, 5u);
  EXPECT_EQ(log.count("/avatar/parameters/Smile"), 1u);
  EXPECT_EQ(log.count("LeftWing"), 1u);
  // Frame ends before the skeleton is complete produce nothing, and say what is missing once.
  send([](auto& p) { p << osc::BeginMessage("/VMC/Ext/Bone/Pos") << "Hips" << 0.f << 1.f << 0.f << 0.f << 0.f << 0.f << 1.f << osc::EndMessage; });
  send([](auto& p) { p << osc::BeginMessage("/VMC/Ext/OK") << 1 << osc::EndMessage; });
  EXPECT_FALSE(rx.take_frame(1));
  EXPECT_EQ(rx.counters().frames_without_rig, 1u);
  EXPECT_EQ(log.count("waiting for the bones LeftUpperLeg, RightUpperLeg, Spine, Head"), 1u);
  // Then a whole frame works.
  rx.feed(bytes_of(test::vmc_bundle(core::rest_pose())), 2);
  EXPECT_TRUE(rx.take_frame(2));
}

TEST(VmcReceiver, LooseMessagesEndAFrameAfterAQuietGap) {
  Collected log;
  auto rx = make_receiver(log);
  // The same frame, one message per datagram, no OK/T: nothing until the sender pauses.
  test::VmcSendOptions o;
  o.root = false;
  o.mark_frames = false;
  const std::vector<char> bundle = test::vmc_bundle(core::rest_pose(), o);
  osc::ReceivedPacket packet(bundle.data(), bundle.size());
  osc::ReceivedBundle b(packet);
  int64_t t = 100;
  for (auto it = b.ElementsBegin(); it != b.ElementsEnd(); ++it) {
    rx.feed(std::as_bytes(std::span(it->Contents(), static_cast<size_t>(it->Size()))), t);
    EXPECT_FALSE(rx.take_frame(t + 1));
    t += 10;
  }
  EXPECT_TRUE(rx.take_frame(t + 20'000));
}

TEST(VmcReceiver, UnityHandednessIndependentOfTheTestSender) {
  // In Unity (left-handed, +Y up, the avatar facing +Z, so its left is -X), Euler(0, 0, 90) on
  // the left upper arm takes -X to -Y: the arm hangs down. Ours (+X the left) is a turn of -90°
  // about +Z.
  Collected log;
  auto rx = make_receiver(log);
  rx.feed(bytes_of(test::vmc_bundle(core::rest_pose())), 0);
  ASSERT_TRUE(rx.take_frame(0));
  std::vector<char> buffer(1024);
  osc::OutboundPacketStream p(buffer.data(), buffer.size());
  const float s = std::sqrt(0.5f);
  p << osc::BeginBundleImmediate << osc::BeginMessage("/VMC/Ext/Bone/Pos") << "LeftUpperArm" << -0.12f << 0.0f << 0.0f << 0.0f
    << 0.0f << s << s << osc::EndMessage << osc::BeginMessage("/VMC/Ext/OK") << 1 << osc::EndMessage << osc::EndBundle;
  rx.feed(std::as_bytes(std::span(buffer.data(), p.Size())), 1);
  auto f = rx.take_frame(1);
  ASSERT_TRUE(f);
  const size_t base = core::kBodyPose + 3 * (16 - 1);
  EXPECT_NEAR(f->pose[base + 0], 0.0, 1e-4);
  EXPECT_NEAR(f->pose[base + 1], 0.0, 1e-4);
  EXPECT_NEAR(f->pose[base + 2], -1.5708, 1e-3);
}

// The whole path: a VMC sender on UDP → splatcast-publish → the server → a viewer's WebSocket.
TEST(VmcEndToEnd, ViewerReceivesTheSendersMotionWithinTwoDegrees) {
  using namespace std::chrono_literals;
  auto server = test::ServerProcess::start("vmc", {});
  ASSERT_TRUE(server && server->http_port != 0) << (server ? server->log() : "no server");
  const auto dir = server->dir();
  auto publisher = test::ChildProcess::start({SPLATCAST_PUBLISH_BIN, "--server", fmt::format("ws://127.0.0.1:{}", server->http_port),
                                              "--room", "stage", "--source", "vmc://127.0.0.1:0", "--identity", "studio",
                                              "--max-datagrams", "2000"},
                                             dir / "publish.log");
  ASSERT_TRUE(publisher->log_contains("listening for OSC on udp 127.0.0.1:", 20s)) << publisher->log();
  const std::string log = publisher->log();
  const size_t at = log.find("udp 127.0.0.1:") + 14;
  const auto udp_port = static_cast<uint16_t>(std::stoi(log.substr(at, log.find_first_not_of("0123456789", at) - at)));

  auto viewer = net::connect_websocket("127.0.0.1", server->http_port, {});
  ASSERT_TRUE(viewer.ok()) << viewer.message();
  proto::ClientMessage join;
  join.mutable_join()->set_room("stage");
  ASSERT_TRUE((*viewer)->send(join).ok());
  ASSERT_TRUE(net::receive_until(**viewer, proto::ServerMessage::kWelcome, 10s));

  const int sender = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sender, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(udp_port);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  auto send_datagram = [&](const std::vector<char>& d) {
    ASSERT_EQ(::sendto(sender, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)), static_cast<ssize_t>(d.size()));
  };

  // In lockstep at 30 Hz: each frame's bundle time tag is its capture time, so the viewer knows
  // which frame it holds. Garbage and unknown addresses go in between, as on a real network.
  auto motion = core::procedural_motion("wave", 2.0, 30.0);
  ASSERT_TRUE(motion.ok());
  const int64_t base = protocol::unix_time_us();
  double worst = 0;
  size_t matched = 0;
  for (size_t k = 0; k < motion->frames.size(); ++k) {
    const int64_t capture = base + static_cast<int64_t>(k) * 33'333;
    test::VmcSendOptions o;
    o.time_tag = test::osc_time_tag(capture);
    send_datagram(test::vmc_bundle(motion->frames[k], o));
    if (k % 10 == 5) send_datagram({'#', 'b', 'u', 'n', 'd', 'l', 'e', '\0', 1, 2, 3});  // cut short
    if (k % 10 == 7) send_datagram({'/', 'x', '\0', '\0', ',', '\0', '\0', '\0'});      // an address of no one's
    const auto deadline = std::chrono::steady_clock::now() + (k == 0 ? 10s : 3s);
    bool found = false;
    while (!found && std::chrono::steady_clock::now() < deadline) {
      auto m = (*viewer)->receive(100ms);
      if (!m || !m->has_frame()) continue;
      if (std::llabs(m->frame().capture_time_us() - capture) > 2) continue;  // an earlier frame, already matched
      core::PoseParams got{};
      ASSERT_FALSE(protocol::decode_pose(m->frame(), got).has_value());
      worst = std::max(worst, test::max_joint_error_degrees(got, motion->frames[k]));
      found = true;
      ++matched;
    }
    ASSERT_TRUE(found) << "frame " << k << " never reached the viewer\n" << publisher->log();
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
  }
  // A flood past the budget is dropped for the rest of its second; the stream goes on after it.
  for (int i = 0; i < 6000; ++i) send_datagram({'x', 'y', 'z', '!'});
  EXPECT_TRUE(publisher->log_contains("more than 2000 datagrams this second", 5s)) << publisher->log();
  std::this_thread::sleep_for(1100ms);
  {
    const int64_t capture = protocol::unix_time_us();
    test::VmcSendOptions o;
    o.time_tag = test::osc_time_tag(capture);
    send_datagram(test::vmc_bundle(motion->frames[0], o));
    bool after_flood = false;
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (!after_flood && std::chrono::steady_clock::now() < deadline) {
      auto m = (*viewer)->receive(100ms);
      after_flood = m && m->has_frame() && std::llabs(m->frame().capture_time_us() - capture) <= 2;
    }
    EXPECT_TRUE(after_flood) << publisher->log();
  }
  ::close(sender);
  EXPECT_EQ(matched, motion->frames.size());
  EXPECT_LT(worst, 2.0) << "worst joint error (degrees) at the viewer";
  // The sender stops: the stream goes idle, and the publisher says so once.
  EXPECT_TRUE(publisher->log_contains("stream idle", 5s)) << publisher->log();
  EXPECT_EQ(publisher->terminate(10s), 0) << publisher->log();
  const std::string out = publisher->log();
  EXPECT_NE(out.find("malformed OSC packet"), std::string::npos) << out;
  size_t lines = 0;
  for (size_t i = out.find("malformed OSC packet"); i != std::string::npos; i = out.find("malformed OSC packet", i + 1)) ++lines;
  EXPECT_LE(lines, 3u) << "thousands of malformed datagrams, each kind logged once";
  std::printf("vmc end to end: %zu frames, worst joint error %.3f degrees\n", matched, worst);
}
