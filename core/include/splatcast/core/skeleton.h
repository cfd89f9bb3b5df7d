// The SMPL-X skeleton (DESIGN.md §3), forward kinematics and skinning transforms (§4 steps 4-5).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "splatcast/core/eigen.h"
#include "splatcast/core/pose.h"

namespace splatcast::core {

inline constexpr int kNumJoints = 55;
inline constexpr int kNumPosedJoints = 22;  // joints 0..21 take rotations from the pose

/// Parent of each SMPL-X joint, -1 for the pelvis.
extern const std::array<int32_t, kNumJoints> kSmplxParents;

/// SMPL-X joint names ("pelvis", "left_hip", …).
const char* joint_name(int joint);

/// The project's neutral rest skeleton: [55, 3] metres, +Y up, floor at y = 0, facing +Z.
std::vector<float> standard_rest_joints();

/// A row-major 3x4 affine transform [L | t] in f32.
using Affine34 = std::array<float, 12>;

/// Rodrigues' formula; identity when |w| < 1e-8.
Mat3d rodrigues(const Vec3d& w);
/// Inverse of rodrigues: the axis-angle of a rotation matrix (|w| in [0, pi]).
Vec3d axis_angle_from_matrix(const Mat3d& r);

/// Forward kinematics of `pose` (79 values) on a skeleton: writes the skinning transform
/// A_j = [I | t_root] G_j [I | -J_j] of every joint to `skin` (size J), and, if `global` is not
/// empty, the posed joint frames G_j (with the root translation applied) to it.
void forward_kinematics(std::span<const float> pose, std::span<const int32_t> parents, std::span<const float> joint_rest,
                        std::span<Affine34> skin, std::span<Mat34d> global = {});

}  // namespace splatcast::core
