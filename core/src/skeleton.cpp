// SMPL-X joint table, the neutral rest skeleton, Rodrigues and forward kinematics in double.
#include "splatcast/core/skeleton.h"

#include <algorithm>
#include <cmath>

namespace splatcast::core {

const std::array<int32_t, kNumJoints> kSmplxParents = {
    -1, 0,  0,  0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  9,  9,  12, 13, 14, 16, 17, 18, 19, 15, 15, 15, 20, 25, 26,
    20, 28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53};

namespace {

const char* const kJointNames[kNumJoints] = {
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle", "right_ankle",
    "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "jaw", "left_eye", "right_eye",
    "left_index1", "left_index2", "left_index3", "left_middle1", "left_middle2", "left_middle3", "left_pinky1",
    "left_pinky2", "left_pinky3", "left_ring1", "left_ring2", "left_ring3", "left_thumb1", "left_thumb2",
    "left_thumb3", "right_index1", "right_index2", "right_index3", "right_middle1", "right_middle2",
    "right_middle3", "right_pinky1", "right_pinky2", "right_pinky3", "right_ring1", "right_ring2", "right_ring3",
    "right_thumb1", "right_thumb2", "right_thumb3"};

// Left side and centre joints of the neutral skeleton; right joints mirror x.
struct RestJoint {
  int joint;
  int mirror;  // the right-side twin, or -1
  float x, y, z;
};
constexpr RestJoint kRest[] = {
    {0, -1, 0.0f, 0.93f, 0.0f},      {1, 2, 0.085f, 0.86f, -0.005f}, {3, -1, 0.0f, 1.04f, -0.02f},
    {4, 5, 0.105f, 0.49f, 0.005f},   {6, -1, 0.0f, 1.17f, -0.01f},   {7, 8, 0.12f, 0.08f, -0.035f},
    {9, -1, 0.0f, 1.23f, 0.0f},      {10, 11, 0.13f, 0.02f, 0.09f},  {12, -1, 0.0f, 1.46f, -0.02f},
    {13, 14, 0.075f, 1.38f, -0.01f}, {15, -1, 0.0f, 1.55f, 0.01f},   {16, 17, 0.18f, 1.40f, -0.02f},
    {18, 19, 0.44f, 1.40f, -0.03f},  {20, 21, 0.68f, 1.40f, -0.02f}, {22, -1, 0.0f, 1.56f, 0.04f},
    {23, 24, 0.032f, 1.62f, 0.085f},
    // left hand: index, middle, pinky, ring, thumb (three joints each); right hand is 40..54
    {25, 40, 0.77f, 1.40f, 0.02f},   {26, 41, 0.80f, 1.40f, 0.022f}, {27, 42, 0.825f, 1.40f, 0.024f},
    {28, 43, 0.775f, 1.40f, 0.0f},   {29, 44, 0.81f, 1.40f, 0.0f},   {30, 45, 0.835f, 1.40f, 0.0f},
    {31, 46, 0.755f, 1.395f, -0.045f}, {32, 47, 0.78f, 1.395f, -0.047f}, {33, 48, 0.80f, 1.395f, -0.048f},
    {34, 49, 0.765f, 1.40f, -0.022f}, {35, 50, 0.795f, 1.40f, -0.023f}, {36, 51, 0.82f, 1.40f, -0.024f},
    {37, 52, 0.71f, 1.385f, 0.035f}, {38, 53, 0.735f, 1.38f, 0.055f}, {39, 54, 0.76f, 1.375f, 0.07f},
};

}  // namespace

const char* joint_name(int joint) { return joint >= 0 && joint < kNumJoints ? kJointNames[joint] : "?"; }

std::vector<float> standard_rest_joints() {
  std::vector<float> j(kNumJoints * 3, 0.0f);
  for (const RestJoint& r : kRest) {
    j[static_cast<size_t>(3 * r.joint)] = r.x;
    j[static_cast<size_t>(3 * r.joint + 1)] = r.y;
    j[static_cast<size_t>(3 * r.joint + 2)] = r.z;
    if (r.mirror >= 0) {
      j[static_cast<size_t>(3 * r.mirror)] = -r.x;
      j[static_cast<size_t>(3 * r.mirror + 1)] = r.y;
      j[static_cast<size_t>(3 * r.mirror + 2)] = r.z;
    }
  }
  return j;
}

Mat3d rodrigues(const Vec3d& w) {
  const double angle = w.norm();
  if (angle < 1e-8) return Mat3d::Identity();
  const Vec3d axis = w / angle;
  Mat3d k;
  k << 0, -axis.z(), axis.y(), axis.z(), 0, -axis.x(), -axis.y(), axis.x(), 0;
  return Mat3d::Identity() + std::sin(angle) * k + (1.0 - std::cos(angle)) * k * k;
}

Vec3d axis_angle_from_matrix(const Mat3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

void forward_kinematics(std::span<const float> pose, std::span<const int32_t> parents, std::span<const float> joint_rest,
                        std::span<Affine34> skin, std::span<Mat34d> global) {
  // The skeleton is the 55 SMPL-X joints (the model validator guarantees it); a fixed array keeps
  // FK free of per-frame allocation.
  const size_t num_joints = std::min<size_t>(parents.size(), kNumJoints);
  const Vec3d t_root(pose[kRootTranslation], pose[kRootTranslation + 1], pose[kRootTranslation + 2]);
  std::array<Mat34d, kNumJoints> g;
  for (size_t j = 0; j < num_joints; ++j) {
    const Vec3d rest(joint_rest[3 * j], joint_rest[3 * j + 1], joint_rest[3 * j + 2]);
    Mat3d r = Mat3d::Identity();
    if (j < static_cast<size_t>(kNumPosedJoints)) {
      const size_t base = j == 0 ? kGlobalOrient : kBodyPose + 3 * (j - 1);
      r = rodrigues(Vec3d(pose[base], pose[base + 1], pose[base + 2]));
    }
    if (parents[j] < 0) {
      g[j].leftCols<3>() = r;
      g[j].col(3) = rest;
    } else {
      const auto p = static_cast<size_t>(parents[j]);
      const Vec3d prest(joint_rest[3 * p], joint_rest[3 * p + 1], joint_rest[3 * p + 2]);
      const Mat3d& pr = g[p].leftCols<3>();
      g[j].leftCols<3>() = pr * r;
      g[j].col(3) = pr * (rest - prest) + g[p].col(3);
    }
  }
  for (size_t j = 0; j < num_joints; ++j) {
    const Vec3d rest(joint_rest[3 * j], joint_rest[3 * j + 1], joint_rest[3 * j + 2]);
    const Mat3d l = g[j].leftCols<3>();
    const Vec3d t = g[j].col(3) - l * rest + t_root;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) skin[j][static_cast<size_t>(4 * r + c)] = static_cast<float>(l(r, c));
      skin[j][static_cast<size_t>(4 * r + 3)] = static_cast<float>(t(r));
    }
    if (!global.empty()) {
      global[j].leftCols<3>() = l;
      global[j].col(3) = g[j].col(3) + t_root;
    }
  }
}

}  // namespace splatcast::core
