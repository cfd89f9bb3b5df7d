// FK and skinning transforms (DESIGN.md §4 steps 4-5) against transforms computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3d rest_joint(const std::vector<float>& rest, int j) {
  return Vec3d(rest[static_cast<size_t>(3 * j)], rest[static_cast<size_t>(3 * j + 1)], rest[static_cast<size_t>(3 * j + 2)]);
}

Vec3d transform_point(const Affine34& a, const Vec3d& x) {
  Vec3d y;
  for (int r = 0; r < 3; ++r) {
    y[r] = a[static_cast<size_t>(4 * r)] * x[0] + a[static_cast<size_t>(4 * r + 1)] * x[1] + a[static_cast<size_t>(4 * r + 2)] * x[2] +
           a[static_cast<size_t>(4 * r + 3)];
  }
  return y;
}

struct Fk {
  std::vector<Affine34> skin = std::vector<Affine34>(kNumJoints);
  std::vector<Mat34d> global = std::vector<Mat34d>(kNumJoints);
  std::vector<float> rest = standard_rest_joints();
  void run(const PoseParams& p) { forward_kinematics(p, kSmplxParents, rest, skin, global); }
  Vec3d joint(int j) const { return global[static_cast<size_t>(j)].col(3); }
};

void set_joint(PoseParams& p, int j, const Vec3d& w) {
  const size_t b = j == 0 ? kGlobalOrient : static_cast<size_t>(kBodyPose + 3 * (j - 1));
  for (int a = 0; a < 3; ++a) p[b + static_cast<size_t>(a)] = static_cast<float>(w[a]);
}

TEST(Skeleton, ParentsMatchTheDesign) {
  EXPECT_EQ(kSmplxParents[0], -1);
  EXPECT_EQ(kSmplxParents[15], 12);
  EXPECT_EQ(kSmplxParents[22], 15);
  EXPECT_EQ(kSmplxParents[25], 20);
  EXPECT_EQ(kSmplxParents[54], 53);
  for (int j = 1; j < kNumJoints; ++j) EXPECT_LT(kSmplxParents[static_cast<size_t>(j)], j);
  EXPECT_STREQ(joint_name(16), "left_shoulder");
}

TEST(Skeleton, RestSkeletonIsUprightAndMirrored) {
  const auto r = standard_rest_joints();
  EXPECT_GT(rest_joint(r, 15).y(), rest_joint(r, 0).y());
  EXPECT_GT(rest_joint(r, 16).x(), 0.0);  // left is +x
  EXPECT_NEAR(rest_joint(r, 16).x(), -rest_joint(r, 17).x(), 1e-7);
  EXPECT_NEAR(rest_joint(r, 7).y(), rest_joint(r, 8).y(), 1e-7);
}

TEST(Skeleton, RodriguesMatchesAngleAxis) {
  const Vec3d w(0.3, -1.1, 0.7);
  const Mat3d expected = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  EXPECT_LT((rodrigues(w) - expected).norm(), 1e-12);
  EXPECT_LT((axis_angle_from_matrix(rodrigues(w)) - w).norm(), 1e-9);
  EXPECT_EQ(rodrigues(Vec3d(1e-9, 0, 0)), Mat3d::Identity());
}

TEST(Fk, RestPoseGivesIdentitySkinning) {
  Fk fk;
  fk.run(rest_pose());
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec3d x(0.3, 1.2, -0.4);
    EXPECT_LT((transform_point(fk.skin[static_cast<size_t>(j)], x) - x).norm(), 1e-6) << j;
    EXPECT_LT((fk.joint(j) - rest_joint(fk.rest, j)).norm(), 1e-6) << j;
  }
}

TEST(Fk, RootRotationAndTranslation) {
  Fk fk;
  PoseParams p = rest_pose();
  p[0] = 1.0f, p[1] = 0.5f, p[2] = -2.0f;
  set_joint(p, 0, Vec3d(0, kPi / 2, 0));
  fk.run(p);
  // A_0 x = R_y(90°)(x − J0) + J0 + t, with R_y(90°)(x, y, z) = (z, y, −x).
  const Vec3d j0 = rest_joint(fk.rest, 0);
  const Vec3d x(0.2, 1.5, 0.1);
  const Vec3d d = x - j0;
  const Vec3d expected = Vec3d(d.z(), d.y(), -d.x()) + j0 + Vec3d(1.0, 0.5, -2.0);
  EXPECT_LT((transform_point(fk.skin[0], x) - expected).norm(), 1e-6);
  // Every joint follows the root rigidly.
  const Vec3d dh = rest_joint(fk.rest, 15) - j0;
  EXPECT_LT((fk.joint(15) - (Vec3d(dh.z(), dh.y(), -dh.x()) + j0 + Vec3d(1.0, 0.5, -2.0))).norm(), 1e-6);
}

TEST(Fk, ElbowBendMovesOnlyTheForearm) {
  Fk fk;
  PoseParams p = rest_pose();
  set_joint(p, 18, Vec3d(0, kPi / 2, 0));  // left elbow
  fk.run(p);
  const Vec3d e = rest_joint(fk.rest, 18), wr = rest_joint(fk.rest, 20);
  const Vec3d d = wr - e;
  EXPECT_LT((fk.joint(20) - (e + Vec3d(d.z(), d.y(), -d.x()))).norm(), 1e-6);
  EXPECT_LT((fk.joint(18) - e).norm(), 1e-6);
  EXPECT_LT((fk.joint(16) - rest_joint(fk.rest, 16)).norm(), 1e-6);
  // A point on the upper arm skinned to the shoulder does not move; one on the forearm rotates.
  const Vec3d on_forearm = e + Vec3d(0.1, 0.02, 0);
  EXPECT_LT((transform_point(fk.skin[18], on_forearm) - (e + Vec3d(0, 0.02, -0.1))).norm(), 1e-6);
  EXPECT_LT((transform_point(fk.skin[16], on_forearm) - on_forearm).norm(), 1e-6);
}

TEST(Fk, HipAndKneeCompose) {
  Fk fk;
  PoseParams p = rest_pose();
  const double a = 0.4, b = 0.9;
  set_joint(p, 1, Vec3d(a, 0, 0));
  set_joint(p, 4, Vec3d(b, 0, 0));
  fk.run(p);
  const Vec3d hip = rest_joint(fk.rest, 1), knee = rest_joint(fk.rest, 4), ankle = rest_joint(fk.rest, 7);
  const Mat3d ra = Eigen::AngleAxisd(a, Vec3d::UnitX()).toRotationMatrix();
  const Mat3d rb = Eigen::AngleAxisd(b, Vec3d::UnitX()).toRotationMatrix();
  EXPECT_LT((fk.joint(4) - (hip + ra * (knee - hip))).norm(), 1e-6);
  EXPECT_LT((fk.joint(7) - (hip + ra * ((knee - hip) + rb * (ankle - knee)))).norm(), 1e-6);
  // Joints 22..54 keep their rest rotation: the right hand is untouched.
  EXPECT_LT((fk.joint(45) - rest_joint(fk.rest, 45)).norm(), 1e-6);
}

}  // namespace
}  // namespace splatcast::core
