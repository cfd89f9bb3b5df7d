// BVH retargeting on the three real rigs, AMASS .npz import, and pose tracks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "core/test_support.h"
#include "splatcast/core/bvh.h"
#include "splatcast/core/npz.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

double joint_angle(const PoseParams& p, int j) {
  const size_t b = j == 0 ? kGlobalOrient : static_cast<size_t>(kBodyPose + 3 * (j - 1));
  return std::sqrt(p[b] * p[b] + p[b + 1] * p[b + 1] + p[b + 2] * p[b + 2]);
}

struct RigCase {
  const char* file;
  size_t frames;
  double fps;
};

class BvhRigs : public ::testing::TestWithParam<RigCase> {};

TEST_P(BvhRigs, RetargetsToSanePoses) {
  const RigCase rc = GetParam();
  auto bvh = read_bvh(test::shared_data(rc.file));
  ASSERT_TRUE(bvh.ok()) << bvh.message();
  BvhRetargetReport report;
  auto seq = retarget_bvh(*bvh, standard_rest_joints(), &report);
  ASSERT_TRUE(seq.ok()) << seq.message();
  EXPECT_EQ(seq->frames.size(), rc.frames);
  EXPECT_NEAR(seq->fps, rc.fps, 0.01);
  // The limbs and spine were all recognised.
  for (int j : {0, 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 18, 19, 20, 21}) {
    EXPECT_GE(report.source_of_joint[static_cast<size_t>(j)], 0) << joint_name(j);
  }
  EXPECT_GT(report.scale, 0.001);
  EXPECT_LT(report.scale, 1.5);
  double max_knee = 0, max_elbow = 0, max_height = 0;
  for (const PoseParams& p : seq->frames) {
    ASSERT_TRUE(validate_pose(p).ok());
    for (int j = 0; j < 22; ++j) ASSERT_LE(joint_angle(p, j), 3.1416) << joint_name(j);
    max_knee = std::max({max_knee, joint_angle(p, 4), joint_angle(p, 5)});
    max_elbow = std::max({max_elbow, joint_angle(p, 18), joint_angle(p, 19)});
    max_height = std::max(max_height, std::fabs(static_cast<double>(p[1])));
    // Knees bend but do not spin: a human knee stays under ~160 degrees.
    ASSERT_LT(joint_angle(p, 4), 2.8);
  }
  EXPECT_GT(max_knee, 0.2);   // the legs move
  EXPECT_GT(max_elbow, 0.05); // so do the arms
  EXPECT_LT(max_height, 1.0); // root height stays within a metre of standing
  // The first frame stands roughly upright: the pelvis tilt is under 45 degrees from ours.
  const Vec3d w(seq->frames[0][3], seq->frames[0][4], seq->frames[0][5]);
  const Vec3d up = rodrigues(w) * Vec3d::UnitY();
  EXPECT_GT(up.y(), 0.7) << rc.file;
}

INSTANTIATE_TEST_SUITE_P(SharedData, BvhRigs,
                         ::testing::Values(RigCase{"mixamo_rig.bvh", 69, 30.0}, RigCase{"mocapbank_clip.bvh", 455, 30.0},
                                           RigCase{"walk_120fps.bvh", 1064, 120.0}));

TEST(Bvh, WalkTravelsAndSwingsItsLegs) {
  auto bvh = read_bvh(test::shared_data("walk_120fps.bvh"));
  ASSERT_TRUE(bvh.ok());
  auto seq = retarget_bvh(*bvh, standard_rest_joints());
  ASSERT_TRUE(seq.ok());
  double travel = 0;
  for (const PoseParams& p : seq->frames) travel = std::max(travel, std::hypot(double{p[0]}, double{p[2]}));
  EXPECT_GT(travel, 1.0);
  EXPECT_LT(travel, 20.0);  // metres, not centimetres
  // Left and right hips swing in opposite phases at some point of the walk.
  bool opposite = false;
  for (const PoseParams& p : seq->frames) {
    const float l = p[kBodyPose + 0], r = p[kBodyPose + 3];
    if (std::fabs(l) > 0.2f && std::fabs(r) > 0.2f && l * r < 0) opposite = true;
  }
  EXPECT_TRUE(opposite);
}

TEST(Bvh, MappingHandlesCommonNamingSchemes) {
  // A tiny "UpperArm_L"-style rig with position channels only on the root.
  const std::string text = R"(HIERARCHY
ROOT pelvis
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Thigh_L { OFFSET 10 -5 0 CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Calf_L { OFFSET 0 -40 0 CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT Foot_L { OFFSET 0 -40 0 CHANNELS 3 Zrotation Xrotation Yrotation End Site { OFFSET 0 0 10 } } } }
  JOINT Thigh_R { OFFSET -10 -5 0 CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Calf_R { OFFSET 0 -40 0 CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT Foot_R { OFFSET 0 -40 0 CHANNELS 3 Zrotation Xrotation Yrotation End Site { OFFSET 0 0 10 } } } }
  JOINT spine_01 { OFFSET 0 10 0 CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT neck_01 { OFFSET 0 40 0 CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT head { OFFSET 0 10 0 CHANNELS 3 Zrotation Xrotation Yrotation End Site { OFFSET 0 15 0 } } }
    JOINT UpperArm_L { OFFSET 15 35 0 CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT lowerarm_l { OFFSET 25 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT Hand_L { OFFSET 25 0 0 CHANNELS 3 Zrotation Xrotation Yrotation } } } }
}
MOTION
Frames: 2
Frame Time: 0.04
0 85 0 0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0
10 85 0 0 0 0  0 0 0  0 60 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0  0 0 0
)";
  auto bvh = parse_bvh(text);
  ASSERT_TRUE(bvh.ok()) << bvh.message();
  BvhRetargetReport report;
  auto seq = retarget_bvh(*bvh, standard_rest_joints(), &report);
  ASSERT_TRUE(seq.ok()) << seq.message();
  EXPECT_EQ(report.source_of_joint[1], 1);   // Thigh_L -> left_hip
  EXPECT_EQ(report.source_of_joint[4], 2);   // Calf_L -> left_knee
  EXPECT_EQ(report.source_of_joint[16], 10); // UpperArm_L -> left_shoulder
  EXPECT_EQ(report.source_of_joint[18], 11); // lowerarm_l -> left_elbow
  EXPECT_EQ(report.source_of_joint[3], 7);   // spine_01 -> spine1 (and spine2, spine3)
  EXPECT_EQ(report.source_of_joint[9], 7);
  EXPECT_EQ(report.source_of_joint[12], 8);  // neck_01
  EXPECT_NEAR(seq->fps, 25.0, 1e-9);
  // Frame 1 bends the left knee 60 degrees about X and moves 10 units along +x. Retargeting matches
  // world bone directions: posed with FK on our skeleton, the shin points along Rx(60°)·(0, −1, 0)
  // and the thigh stays vertical, although our rest legs are slightly splayed.
  std::vector<Affine34> skin(kNumJoints);
  std::vector<Mat34d> global(kNumJoints);
  const auto rest = standard_rest_joints();
  forward_kinematics(seq->frames[1], kSmplxParents, rest, skin, global);
  const Vec3d shin = (global[7].col(3) - global[4].col(3)).normalized();
  const Vec3d thigh = (global[4].col(3) - global[1].col(3)).normalized();
  EXPECT_LT((shin - Vec3d(0, -0.5, -0.8660254)).norm(), 1e-4) << shin.transpose();
  EXPECT_LT((thigh - Vec3d(0, -1, 0)).norm(), 1e-4) << thigh.transpose();
  EXPECT_NEAR(joint_angle(seq->frames[1], 4), 60.0 * 3.14159265 / 180.0, 0.2);
  EXPECT_NEAR(seq->frames[1][0], 10.0 * report.scale, 1e-5);
  EXPECT_NEAR(report.scale, 0.0103, 0.001);
  EXPECT_LT(joint_angle(seq->frames[0], 1), 0.25);
}

TEST(BvhMalformed, Errors) {
  const std::string head = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "expected 'HIERARCHY'"},
      {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 x 0\n", "line 4"},
      {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 7 a\n", "CHANNELS count"},
      {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Wrotation\n}\n", "unknown channel"},
      {head + "Frames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n", "truncated motion"},
      {head + "Frames: 1\nFrame Time: 0.1\n1 2 3 4\n", "more values"},
      {head + "Frames: 1\nFrame Time: 0\n1 2 3\n", "Frame Time"},
      {head + "Frames: 1\nFrame Time: 0.1\n1 nan 3\n", "not a finite number"},
      {head + "Frames: 0\nFrame Time: 0.1\n", "0 frames"},
      {head + "Frames: 99999999\nFrame Time: 0.1\n", "limit"},
      {"HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 0\n JOINT B\n {\n", "expected 'OFFSET'"},
  };
  for (const auto& [text, fragment] : cases) {
    auto b = parse_bvh(text);
    ASSERT_FALSE(b.ok()) << fragment;
    EXPECT_NE(b.message().find(fragment), std::string::npos) << "'" << b.message() << "' lacks '" << fragment << "'";
  }
  // Deep nesting is bounded, not a stack overflow.
  std::string deep = "HIERARCHY\nROOT J\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  for (int i = 0; i < 5000; ++i) deep += "JOINT J\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  auto d = parse_bvh(deep);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.message().find("deeper"), std::string::npos) << d.message();
  // A rig without recognisable legs cannot be retargeted, and says why.
  auto single = parse_bvh(head + "Frames: 1\nFrame Time: 0.1\n1 2 3\n");
  ASSERT_TRUE(single.ok());
  auto r = retarget_bvh(*single, standard_rest_joints());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("left_hip"), std::string::npos);
}

TEST(Npz, ReadsADeflatedAmassFileWrittenByPython) {
  auto seq = read_amass_npz(std::filesystem::path(SPLATCAST_TEST_DATA) / "amass_tiny.npz");
  ASSERT_TRUE(seq.ok()) << seq.message();
  ASSERT_EQ(seq->frames.size(), 6u);
  EXPECT_EQ(seq->fps, 60.0);
  // The Z-up root (+90 degrees about X) becomes our upright rest orientation.
  for (const PoseParams& p : seq->frames) EXPECT_LT(joint_angle(p, 0), 1e-5);
  EXPECT_NEAR(seq->frames[5][0], 0.5f, 1e-6);  // trans x
  EXPECT_NEAR(seq->frames[5][1], 0.0f, 1e-6);  // height relative to frame 0
  EXPECT_NEAR(seq->frames[5][kBodyPose + 9], 1.0f, 1e-6);  // left knee
}

TEST(Npz, OwnWriterRoundTripAndErrors) {
  std::map<std::string, NpyArray> arrays;
  arrays["poses"] = {"<f8", {3, 66}, std::vector<double>(198, 0.1)};
  arrays["trans"] = {"<f8", {3, 3}, {0, 0, 0, 1, 0, 0, 2, 0, 0}};
  arrays["mocap_frame_rate"] = {"<f8", {}, {30}};
  const auto bytes = serialize_npz(arrays);
  auto parsed = parse_npz(bytes);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  EXPECT_EQ((*parsed)["poses"].shape, (std::vector<uint64_t>{3, 66}));
  AmassOptions y_up;
  y_up.z_up = false;
  auto seq = amass_from_npz(*parsed, y_up);
  ASSERT_TRUE(seq.ok()) << seq.message();
  EXPECT_NEAR(seq->frames[2][0], 2.0f, 1e-6);
  EXPECT_NEAR(seq->frames[1][kBodyPose], 0.1f, 1e-6);

  auto missing = arrays;
  missing.erase("trans");
  EXPECT_NE(amass_from_npz(*parse_npz(serialize_npz(missing))).message().find("trans"), std::string::npos);
  auto narrow = arrays;
  narrow["poses"] = {"<f8", {3, 10}, std::vector<double>(30, 0)};
  EXPECT_FALSE(amass_from_npz(*parse_npz(serialize_npz(narrow))).ok());
  auto huge = arrays;
  huge["poses"] = {"<f8", {3, 66}, std::vector<double>(198, 50.0)};
  EXPECT_FALSE(amass_from_npz(*parse_npz(serialize_npz(huge))).ok());
  // Corruptions: CRC, truncation, not a zip.
  auto bad = bytes;
  bad[100] ^= std::byte{1};
  auto crc = parse_npz(bad);
  ASSERT_FALSE(crc.ok());
  EXPECT_NE(crc.message().find("CRC"), std::string::npos);
  EXPECT_FALSE(parse_npz(std::span(bytes).first(bytes.size() / 2)).ok());
  std::vector<std::byte> junk(100, std::byte{7});
  EXPECT_NE(parse_npz(junk).message().find("zip"), std::string::npos);
}

TEST(PoseTrack, RoundTripAndValidation) {
  auto walk = procedural_motion("walk", 1.0, 30.0);
  ASSERT_TRUE(walk.ok());
  walk->frames[3][0] = 12.345678f;
  PoseTrack track = track_from_sequence(*walk);
  const auto bytes = serialize_pose_track(track);
  EXPECT_EQ(bytes.size(), kPoseTrackHeaderBytes + 30 * kPoseTrackRecordBytes);
  EXPECT_EQ(kPoseTrackRecordBytes, 172u);
  auto back = parse_pose_track(bytes);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->frames.size(), 30u);
  EXPECT_EQ(back->time_us[29], std::llround(29 * 1e6 / 30));
  EXPECT_EQ(back->frames[3][0], 12.345678f);  // root translation is f32
  for (size_t i = 3; i < kPoseSize; ++i) EXPECT_NEAR(back->frames[10][i], walk->frames[10][i], 2e-3);

  auto corrupt = [&](size_t at, std::vector<uint8_t> v) {
    auto b = bytes;
    for (size_t i = 0; i < v.size(); ++i) b[at + i] = std::byte{v[i]};
    return parse_pose_track(b);
  };
  EXPECT_NE(corrupt(0, {'X'}).message().find("magic"), std::string::npos);
  EXPECT_NE(corrupt(8, {2}).message().find("version"), std::string::npos);
  EXPECT_NE(corrupt(12, {78}).message().find("parameters"), std::string::npos);
  EXPECT_NE(corrupt(16, {31}).message().find("frame count"), std::string::npos);
  EXPECT_NE(corrupt(20, {0, 0, 0, 0}).message().find("fps"), std::string::npos);
  // Frame 2's timestamp set to 0: time goes backwards.
  EXPECT_NE(corrupt(kPoseTrackHeaderBytes + 2 * kPoseTrackRecordBytes, {0, 0, 0, 0, 0, 0, 0, 0}).message().find("back in time"),
            std::string::npos);
  // A NaN f16 joint value in frame 1.
  EXPECT_NE(corrupt(kPoseTrackHeaderBytes + kPoseTrackRecordBytes + 30, {0x00, 0x7e}).message().find("frame 1"), std::string::npos);
  EXPECT_FALSE(parse_pose_track(std::span(bytes).first(10)).ok());

  const auto dir = test::temp_dir("spt");
  ASSERT_TRUE(write_pose_track(track, dir / "w.spt").ok());
  auto seq = read_pose_source(dir / "w.spt");
  ASSERT_TRUE(seq.ok()) << seq.message();
  EXPECT_EQ(seq->frames.size(), 30u);
  EXPECT_FALSE(read_pose_source(dir / "w.txt").ok());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace splatcast::core
