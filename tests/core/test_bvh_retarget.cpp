// The BVH retarget on rigs unlike ours (tests/core/bvh_rigs.h): each must give back the known
// SMPL-X motion it was built from, within 2° per joint and 1 cm of root path, and the report
// must say what it found.
#include <gtest/gtest.h>

#include "core/bvh_rigs.h"
#include "splatcast/core/bvh.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

constexpr double kMaxJointDegrees = 2.0;
constexpr double kMaxRootMetres = 0.01;

double angle_between(const PoseParams& a, const PoseParams& b, int j) {
  const size_t base = j == 0 ? kGlobalOrient : static_cast<size_t>(kBodyPose + 3 * (j - 1));
  const Mat3d ra = rodrigues(Vec3d(a[base], a[base + 1], a[base + 2]));
  const Mat3d rb = rodrigues(Vec3d(b[base], b[base + 1], b[base + 2]));
  return axis_angle_from_matrix(ra.transpose() * rb).norm() * 180.0 / 3.14159265358979323846;
}

class RigVariants : public ::testing::TestWithParam<test::RigVariant> {};

TEST_P(RigVariants, GiveBackTheKnownMotion) {
  const test::RigVariant& variant = GetParam();
  const auto rest = standard_rest_joints();
  const test::BuiltRig rig = test::build_rig(variant, test::known_motion(), rest);
  auto bvh = parse_bvh(rig.bvh);
  ASSERT_TRUE(bvh.ok()) << bvh.message();
  BvhRetargetReport report;
  auto seq = retarget_bvh(*bvh, rest, &report);
  ASSERT_TRUE(seq.ok()) << seq.message();
  ASSERT_EQ(seq->frames.size(), rig.expected.frames.size());
  EXPECT_NEAR(seq->fps, rig.expected.fps, 1e-6);
  for (int j = 0; j < 22; ++j) EXPECT_GE(report.source_of_joint[static_cast<size_t>(j)], 0) << joint_name(j);
  double worst_angle = 0, worst_root = 0;
  int worst_joint = -1;
  for (size_t f = 0; f < seq->frames.size(); ++f) {
    for (int j = 0; j < 22; ++j) {
      const double a = angle_between(seq->frames[f], rig.expected.frames[f], j);
      if (a > worst_angle) worst_angle = a, worst_joint = j;
    }
    for (int i = 0; i < 3; ++i) worst_root = std::max(worst_root, std::fabs(double{seq->frames[f][static_cast<size_t>(i)]} -
                                                                           double{rig.expected.frames[f][static_cast<size_t>(i)]}));
  }
  std::printf("%s: worst %.2e deg, root %.2e m\n", variant.label.c_str(), worst_angle, worst_root);
  EXPECT_LT(worst_angle, kMaxJointDegrees) << "worst joint " << (worst_joint >= 0 ? joint_name(worst_joint) : "-");
  EXPECT_LT(worst_root, kMaxRootMetres);
  EXPECT_NEAR(report.scale, 1.0 / variant.units_per_metre, 1e-6 / variant.units_per_metre);
  EXPECT_EQ(report.up_axis, variant.z_up ? "+Z" : "+Y");
  // What the report says of the rig.
  EXPECT_EQ(bvh->joints[static_cast<size_t>(report.source_of_joint[0])].name.find("Trajectory"), std::string::npos);
  EXPECT_EQ(report.above_pelvis.size(), variant.trajectory == test::RigTrajectory::kNone ? 0u : 1u);
  const bool t_pose = variant.rest == test::RigRest::kTPose && variant.pelvis_tilt_degrees == 0 && !variant.lying_rest;
  bool warned_lying = false;
  for (const auto& w : report.warnings) warned_lying = warned_lying || w.find("the rest pose lies along") != std::string::npos;
  EXPECT_EQ(warned_lying, variant.lying_rest);
  bool warned_rest = false;
  for (const auto& w : report.warnings) warned_rest = warned_rest || w.find("not a T-pose") != std::string::npos;
  EXPECT_EQ(warned_rest, !t_pose);
  if (variant.rest == test::RigRest::kAPose) {
    EXPECT_NEAR(report.arm_drop_degrees, 45.0, 1.0);
  }
  if (variant.pelvis_tilt_degrees > 0) {
    EXPECT_NEAR(report.pelvis_tilt_degrees, variant.pelvis_tilt_degrees, 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Rigs, RigVariants, ::testing::ValuesIn(test::rig_variants()),
                         [](const ::testing::TestParamInfo<test::RigVariant>& p) {
                           std::string name = p.param.label;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(BvhRetarget, RefusesRigsWithoutPelvisSpineOrLegs) {
  const auto rest = standard_rest_joints();
  const test::BuiltRig rig = test::build_rig(test::rig_variants()[0], test::known_motion(), rest);
  auto refused = [&](const std::string& from, const std::string& to, const std::string& fragment) {
    std::string text = rig.bvh;
    for (size_t at = 0; (at = text.find(from, at)) != std::string::npos; at += to.size()) text.replace(at, from.size(), to);
    auto bvh = parse_bvh(text);
    ASSERT_TRUE(bvh.ok()) << bvh.message();
    auto seq = retarget_bvh(*bvh, rest);
    ASSERT_FALSE(seq.ok()) << "accepted without " << from;
    EXPECT_NE(seq.message().find(fragment), std::string::npos) << seq.message();
  };
  refused("mixamorig:LeftUpLeg", "mixamorig:Thing1", "no joint recognised as left_hip");
  refused("mixamorig:Head", "mixamorig:Thing2", "no joint recognised as head");
}

TEST(BvhRetarget, ReportsTheTrajectoryNodeAndUnmappedJoints) {
  const auto rest = standard_rest_joints();
  const auto variants = test::rig_variants();
  const test::BuiltRig rig = test::build_rig(variants[1], test::known_motion(), rest);  // trajectory + heading
  std::string text = rig.bvh;
  // Toes the retarget cannot name: unmapped, and said so.
  for (const char* toe : {"LeftToeBase", "RightToeBase"}) text.replace(text.find(toe), std::string(toe).size(), "Nub");
  auto bvh = parse_bvh(text);
  ASSERT_TRUE(bvh.ok()) << bvh.message();
  BvhRetargetReport report;
  ASSERT_TRUE(retarget_bvh(*bvh, rest, &report).ok());
  ASSERT_EQ(report.above_pelvis.size(), 1u);
  EXPECT_EQ(bvh->joints[static_cast<size_t>(report.above_pelvis[0])].name, "Trajectory");
  EXPECT_EQ(bvh->joints[static_cast<size_t>(report.source_of_joint[0])].name, "Hips");
  bool unmapped = false;
  for (const auto& w : report.warnings) unmapped = unmapped || w.find("joints unmapped (they follow their parent): left_foot, right_foot") != std::string::npos;
  EXPECT_TRUE(unmapped);
}

}  // namespace
}  // namespace splatcast::core
