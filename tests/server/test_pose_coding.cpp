// The fixed-point pose coding (docs/pose-coding.md): round trips and their error bound, deltas and
// their references, hostile payloads, and the outbox's choice of form per viewer.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "splatcast/core/motion.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/protocol.h"

namespace splatcast::protocol {
namespace {

double joint_error_deg(const core::PoseParams& a, const core::PoseParams& b, int joint) {
  const size_t o = static_cast<size_t>(core::kGlobalOrient + 3 * joint);
  const core::Mat3d ra = core::rodrigues(core::Vec3d(a[o], a[o + 1], a[o + 2]));
  const core::Mat3d rb = core::rodrigues(core::Vec3d(b[o], b[o + 1], b[o + 2]));
  return core::axis_angle_from_matrix(ra.transpose() * rb).norm() * 180.0 / M_PI;
}

core::PoseParams random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1, 1);
  core::PoseParams p{};
  for (size_t i = 0; i < 3; ++i) p[i] = 900 * u(rng);
  for (int j = 0; j < 22; ++j) {
    // Any axis, any angle up to the bound of validate_pose (2π).
    core::Vec3d axis(u(rng), u(rng), u(rng));
    axis = axis.normalized() * (6.28 * (0.5 + 0.5 * u(rng)));
    for (int c = 0; c < 3; ++c) p[static_cast<size_t>(core::kGlobalOrient + 3 * j + c)] = static_cast<float>(axis[c]);
  }
  for (int e = 0; e < core::kNumExpression; ++e) p[static_cast<size_t>(core::kExpression + e)] = 9.9f * u(rng);
  return p;
}

// A ServerMessage holding `pose` as the hub fans it out (f16, stamped).
SharedMessage hub_frame(const core::PoseParams& pose, uint64_t sequence, int64_t capture_us) {
  proto::ServerMessage m;
  encode_pose(pose, *m.mutable_frame());
  m.mutable_frame()->set_stream_id(4);
  m.mutable_frame()->set_sequence(sequence);
  m.mutable_frame()->set_capture_time_us(capture_us);
  m.mutable_frame()->set_server_delay_us(700);
  return encode(std::move(m));
}

proto::PoseFrame coded_frame(uint64_t sequence, std::string coded) {
  proto::PoseFrame f;
  f.set_sequence(sequence);
  f.set_coded(std::move(coded));
  return f;
}

TEST(PoseCoding, KeyFramesRoundTripWithinTheBoundOverAnyValidPose) {
  std::mt19937 rng(11);
  const double bound_deg = std::sqrt(3.0) / 2 * kAngleStep * 180 / M_PI;
  EXPECT_LT(bound_deg, 0.1);
  double worst = 0;
  for (int n = 0; n < 2000; ++n) {
    const core::PoseParams pose = random_pose(rng);
    ASSERT_TRUE(core::validate_pose(pose));
    std::string key;
    write_key(to_fixed(pose), key);
    ASSERT_EQ(key.size(), kKeyFrameBytes);
    PoseStreamDecoder decoder;
    core::PoseParams back{};
    std::string why;
    ASSERT_EQ(decoder.decode(coded_frame(1, key), back, &why), PoseDecode::kDecoded) << why;
    for (int j = 0; j < 22; ++j) worst = std::max(worst, joint_error_deg(pose, back, j));
    for (size_t i = 0; i < 3; ++i) EXPECT_LE(std::fabs(back[i] - pose[i]), kRootStep / 2 + 1e-4) << i;
    for (int e = 0; e < core::kNumExpression; ++e) {
      const auto i = static_cast<size_t>(core::kExpression + e);
      EXPECT_LE(std::fabs(back[i] - pose[i]), kExpressionStep / 2 + 1e-6);
    }
  }
  EXPECT_LE(worst, bound_deg + 1e-3);
  EXPECT_GT(worst, 0.5 * bound_deg);  // the test poses do reach the bound's scale
}

TEST(PoseCoding, DeltasRebuildEveryFrameExactlyAndStaySmall) {
  auto walk = core::procedural_motion("walk", 4.0, 60.0);
  ASSERT_TRUE(walk);
  PoseStreamEncoder encoder;
  PoseStreamDecoder decoder;
  const auto t0 = Clock::now();
  size_t keys = 0, delta_bytes = 0, deltas = 0;
  for (size_t i = 0; i < walk->frames.size(); ++i) {
    const auto at = t0 + std::chrono::microseconds(16667 * static_cast<int64_t>(i));
    const int64_t capture = 1'800'000'000'000'000 + 16667 * static_cast<int64_t>(i);
    const SharedMessage frame = hub_frame(walk->frames[i], 10 + 2 * i, capture);  // sequences need not be consecutive
    const SharedCodedFrame coded = encoder.encode(frame, at);
    ASSERT_TRUE(coded && coded->key);
    ASSERT_EQ(coded->sequence, 10 + 2 * i);
    const SharedMessage& sent = coded->delta ? coded->delta : coded->key;
    if (coded->delta) {
      EXPECT_EQ(coded->reference, 10 + 2 * (i - 1));
      EXPECT_EQ(sent->message.frame().capture_time_us(), 0) << "a delta carries its capture time as a step";
      delta_bytes += sent->bytes.size();
      ++deltas;
    } else {
      ++keys;
    }
    EXPECT_EQ(sent->received_us, capture + 700);
    core::PoseParams received{}, back{};
    ASSERT_FALSE(decode_pose(frame->message.frame(), received));
    ASSERT_EQ(decoder.decode(sent->message.frame(), back), PoseDecode::kDecoded) << "frame " << i;
    EXPECT_EQ(decoder.capture_time_us(), capture);
    // Exactly the fixed-point pose of what the server received, whichever form carried it.
    core::PoseParams expected{};
    from_fixed(to_fixed(received), expected);
    for (size_t v = 0; v < core::kPoseSize; ++v) ASSERT_EQ(back[v], expected[v]) << "frame " << i << " parameter " << v;
  }
  EXPECT_EQ(keys, (walk->frames.size() + 59) / 60) << "one key frame a second";
  ASSERT_GT(deltas, 0u);
  EXPECT_LT(static_cast<double>(delta_bytes) / static_cast<double>(deltas), 70.0) << "ServerMessage bytes of a delta";
}

TEST(PoseCoding, ADeltaWithoutItsReferenceWaitsForAKeyFrame) {
  auto walk = core::procedural_motion("walk", 1.0, 60.0);
  ASSERT_TRUE(walk);
  PoseStreamEncoder encoder;
  const auto t0 = Clock::now();
  std::vector<SharedCodedFrame> coded;
  for (size_t i = 0; i < 4; ++i) coded.push_back(encoder.encode(hub_frame(walk->frames[i], i + 1, 1000 + static_cast<int64_t>(i)), t0));
  ASSERT_FALSE(coded[0]->delta);
  ASSERT_TRUE(coded[1]->delta && coded[2]->delta && coded[3]->delta);
  PoseStreamDecoder decoder;
  core::PoseParams pose{};
  // A delta before any key frame, and after a missed frame: skipped, the state kept.
  EXPECT_EQ(decoder.decode(coded[1]->delta->message.frame(), pose), PoseDecode::kNeedsKey);
  ASSERT_EQ(decoder.decode(coded[0]->key->message.frame(), pose), PoseDecode::kDecoded);
  EXPECT_EQ(decoder.decode(coded[2]->delta->message.frame(), pose), PoseDecode::kNeedsKey);
  EXPECT_EQ(decoder.reference_sequence(), 1u);
  ASSERT_EQ(decoder.decode(coded[2]->key->message.frame(), pose), PoseDecode::kDecoded);
  ASSERT_EQ(decoder.decode(coded[3]->delta->message.frame(), pose), PoseDecode::kDecoded);
  // An f16 frame (a Welcome's latest frame) decodes and leaves no reference.
  proto::PoseFrame f16;
  encode_pose(walk->frames[5], f16);
  f16.set_sequence(9);
  ASSERT_EQ(decoder.decode(f16, pose), PoseDecode::kDecoded);
  EXPECT_FALSE(decoder.has_reference());
}

TEST(PoseCoding, HostilePayloadsAreRefusedWithAReasonAndChangeNothing) {
  PoseStreamDecoder decoder;
  core::PoseParams pose{};
  const FixedPose zero{};
  std::string key;
  write_key(zero, key);
  ASSERT_EQ(decoder.decode(coded_frame(5, key), pose), PoseDecode::kDecoded);
  auto refused = [&](const proto::PoseFrame& f, const char* what) {
    std::string why;
    const core::PoseParams before = pose;
    EXPECT_EQ(decoder.decode(f, pose, &why), PoseDecode::kInvalid) << what;
    EXPECT_NE(why.find("frame"), std::string::npos) << what << ": " << why;
    EXPECT_EQ(pose, before) << what;
    EXPECT_EQ(decoder.reference_sequence(), 5u) << what;
    return why;
  };
  refused(coded_frame(6, key.substr(0, key.size() - 1)), "a short key frame");
  refused(coded_frame(6, key + '\0'), "a long key frame");
  std::string padded = key;
  padded.back() = static_cast<char>(0x80);  // a padding bit set
  refused(coded_frame(6, padded), "padding");
  refused(coded_frame(6, std::string("\x07", 1)), "an unknown kind");
  // A key frame whose root is past ±1000 m (the 24-bit field holds more).
  FixedPose far{};
  far[0] = kMaxRootFixed;
  std::string far_key;
  write_key(far, far_key);
  far_key[1] = static_cast<char>(0xff);  // 4 096 000 + 255 steps
  EXPECT_NE(refused(coded_frame(6, far_key), "root out of range").find("parameter 0"), std::string::npos);
  std::string delta;
  ASSERT_TRUE(write_delta(zero, zero, 1, 16667, delta));
  refused(coded_frame(6, delta.substr(0, delta.size() - 1)), "a truncated delta");
  refused(coded_frame(6, delta + '\0'), "bytes after a delta");
  std::string gap0 = delta;
  gap0[1] = 0;
  refused(coded_frame(6, gap0), "gap 0");
  refused(coded_frame(0, delta), "a gap past the sequence");
  std::string wide = delta;
  wide.back() = static_cast<char>(0xff);  // the last group claims widths past 15 bits or more values
  refused(coded_frame(6, wide), "a malformed group");
  proto::PoseFrame both = coded_frame(6, key);
  encode_pose(core::PoseParams{}, both);
  refused(both, "pose and coded both set");
  // Deltas that walk a value out of range are refused too.
  FixedPose edge{};
  edge[3] = kMaxAngleFixed;
  std::string edge_key, step_out;
  write_key(edge, edge_key);
  ASSERT_EQ(decoder.decode(coded_frame(7, edge_key), pose), PoseDecode::kDecoded);
  FixedPose past = edge;
  past[3] += 1;
  ASSERT_TRUE(write_delta(past, edge, 1, 1, step_out));
  std::string why;
  EXPECT_EQ(decoder.decode(coded_frame(8, step_out), pose, &why), PoseDecode::kInvalid);
  EXPECT_NE(why.find("parameter 3"), std::string::npos) << why;
  // Random bytes after a key frame: refused or decoded, never a crash, always in range.
  std::mt19937 rng(5);
  for (int n = 0; n < 20000; ++n) {
    std::string bytes(1 + rng() % 160, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    bytes[0] = static_cast<char>(1 + rng() % 2);
    PoseStreamDecoder d;
    ASSERT_EQ(d.decode(coded_frame(3, key), pose), PoseDecode::kDecoded);
    if (d.decode(coded_frame(4, bytes), pose) == PoseDecode::kDecoded) {
      ASSERT_TRUE(std::isfinite(pose[0]));
    }
  }
}

TEST(PoseCoding, TheOutboxSendsADeltaOnlyOnTopOfWhatThisViewerGot) {
  auto walk = core::procedural_motion("walk", 1.0, 60.0);
  ASSERT_TRUE(walk);
  PoseStreamEncoder encoder;
  const auto t0 = Clock::now();
  Outbox delta_viewer(1 << 20), f16_viewer(1 << 20);
  delta_viewer.set_delta_coding(true);
  auto push = [&](uint64_t seq) {
    const SharedMessage frame = hub_frame(walk->frames[seq], seq, 5000 + static_cast<int64_t>(seq));
    const SharedCodedFrame coded = encoder.encode(frame, t0 + std::chrono::milliseconds(16 * seq));
    delta_viewer.push_frame(4, frame, coded);
    f16_viewer.push_frame(4, frame, coded);
  };
  auto pop = [&](Outbox& box) {
    SharedMessage m = box.pop(Clock::now());
    box.completed();
    return m;
  };
  PoseStreamDecoder decoder;
  core::PoseParams pose{};
  auto receive = [&](uint64_t seq) {
    SharedMessage m = pop(delta_viewer);
    EXPECT_TRUE(m && m->message.frame().sequence() == seq);
    EXPECT_EQ(decoder.decode(m->message.frame(), pose), PoseDecode::kDecoded) << "frame " << seq;
    EXPECT_FALSE(pop(f16_viewer)->message.frame().pose().empty()) << "the f16 viewer gets f16";
    return static_cast<uint8_t>(m->message.frame().coded().at(0));
  };
  push(1);
  EXPECT_EQ(receive(1), kCodedKey) << "the first frame";
  push(2);
  EXPECT_EQ(receive(2), kCodedDelta);
  push(3);
  push(4);  // replaces 3 unsent: 4's delta is from 3, which this viewer never got
  EXPECT_EQ(receive(4), kCodedKey);
  push(5);
  EXPECT_EQ(receive(5), kCodedDelta);
  EXPECT_EQ(delta_viewer.key_frames_sent(), 2u);
  EXPECT_EQ(delta_viewer.dropped(), 1u);
  // A frame without coded forms (f16) resets the viewer's reference: the next one goes as a key.
  delta_viewer.push_frame(4, hub_frame(walk->frames[6], 6, 6000));
  EXPECT_FALSE(pop(delta_viewer)->message.frame().pose().empty());
  pop(f16_viewer);
  ASSERT_EQ(decoder.decode(hub_frame(walk->frames[6], 6, 6000)->message.frame(), pose), PoseDecode::kDecoded);
  push(7);
  EXPECT_EQ(receive(7), kCodedKey);
  // A stream that left and came back under the same id starts from a key frame.
  delta_viewer.drop_stream(4);
  push(8);
  EXPECT_EQ(receive(8), kCodedKey);
}

TEST(PoseCoding, PublishersMaySendOnlyF16AndJoinsOnlyKnownCodings) {
  proto::ClientMessage m;
  *m.mutable_frame() = coded_frame(1, std::string(kKeyFrameBytes, '\0'));
  encode_pose(core::PoseParams{}, *m.mutable_frame());
  auto r = check_client_message(m);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("frame.coded"), std::string::npos);
  m.mutable_frame()->clear_coded();
  EXPECT_FALSE(check_client_message(m));
  m.mutable_frame()->set_capture_time_us(INT64_MIN);
  r = check_client_message(m);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("capture_time_us"), std::string::npos);
  proto::ClientMessage join;
  join.mutable_join()->set_room("r");
  join.mutable_join()->set_pose_coding(static_cast<proto::PoseCoding>(9));
  r = check_client_message(join);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("pose_coding"), std::string::npos);
  join.mutable_join()->set_pose_coding(proto::POSE_CODING_DELTA);
  EXPECT_FALSE(check_client_message(join));
}

}  // namespace
}  // namespace splatcast::protocol
